#include "engine/onnx.hpp"

#include "core/files.hpp"
#include "engine/network_plan.hpp"

#include <onnx/onnx_pb.h>

#include <bit>
#include <climits>
#include <cstring>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace vkface {

namespace {

static_assert(std::endian::native == std::endian::little, "ONNX raw_data encoding assumes a little-endian host");

constexpr const char* kBatchParam = "batch";

// An input always has a shape (empty dims: a scalar); an output without dims has a size left to infer.
void writeValueInfo(const graph::ValueInfo& v, bool isInput, onnx::ValueInfoProto& out) {
    out.set_name(v.name);
    onnx::TypeProto_Tensor* t = out.mutable_type()->mutable_tensor_type();
    t->set_elem_type(onnx::TensorProto_DataType_FLOAT);
    if (v.dims.empty() && !isInput) {
        return;
    }
    onnx::TensorShapeProto* shape = t->mutable_shape();
    for (std::size_t i = 0; i < v.dims.size(); ++i) {
        onnx::TensorShapeProto_Dimension* d = shape->add_dim();
        if (i == 0) {
            d->set_dim_param(kBatchParam);
        } else {
            d->set_dim_value(v.dims[i]);
        }
    }
}

Result<void> writeTensor(const std::string& name, const graph::TensorData& data, onnx::TensorProto& out) {
    const std::size_t held = data.isInteger ? data.ints.size() : data.values.size();
    for (std::int64_t d : data.dims) {
        if (d < 0) {
            return makeError(fmt::format("weights '{}' have a negative dimension", name));
        }
    }
    if (held != data.elements()) {
        return makeError(
            fmt::format("weights '{}' hold {} values but their shape needs {}", name, held, data.elements()));
    }
    out.set_name(name);
    for (std::int64_t d : data.dims) {
        out.add_dims(d);
    }
    out.set_data_type(data.isInteger ? onnx::TensorProto_DataType_INT64 : onnx::TensorProto_DataType_FLOAT);
    std::string& raw = *out.mutable_raw_data();
    raw.resize(data.isInteger ? data.ints.size() * sizeof(std::int64_t) : data.values.size() * sizeof(float));
    if (!raw.empty()) {
        std::memcpy(raw.data(), data.isInteger ? static_cast<const void*>(data.ints.data()) : data.values.data(),
                    raw.size());
    }
    return {};
}

void writeAttribute(const std::string& name, const graph::Attribute& value, onnx::AttributeProto& out) {
    out.set_name(name);
    if (const auto* i = std::get_if<std::int64_t>(&value)) {
        out.set_type(onnx::AttributeProto_AttributeType_INT);
        out.set_i(*i);
    } else if (const auto* f = std::get_if<float>(&value)) {
        out.set_type(onnx::AttributeProto_AttributeType_FLOAT);
        out.set_f(*f);
    } else if (const auto* s = std::get_if<std::string>(&value)) {
        out.set_type(onnx::AttributeProto_AttributeType_STRING);
        out.set_s(*s);
    } else if (const auto* is = std::get_if<std::vector<std::int64_t>>(&value)) {
        out.set_type(onnx::AttributeProto_AttributeType_INTS);
        out.mutable_ints()->Add(is->begin(), is->end());
    } else {
        const auto& fs = std::get<std::vector<float>>(value);
        out.set_type(onnx::AttributeProto_AttributeType_FLOATS);
        out.mutable_floats()->Add(fs.begin(), fs.end());
    }
}

// Output shapes from the planner, for outputs whose dims the graph leaves out: readers such as OpenCV and the
// ONNX checker need them. Empty where the graph cannot be planned (such a model still imports here).
std::vector<std::vector<std::int64_t>> outputShapes(const graph::Graph& g) {
    std::vector<std::vector<std::int64_t>> shapes(g.outputs.size());
    bool needed = false;
    for (const graph::ValueInfo& out : g.outputs) {
        needed = needed || out.dims.empty();
    }
    graph::Graph copy = needed ? g : graph::Graph{};
    if (!needed || !copy.validate()) {
        return shapes;
    }
    Result<plan::Plan> planned = plan::planNetwork(copy, 1);
    if (!planned || planned->outputValues.size() != shapes.size()) {
        return shapes;
    }
    for (std::size_t i = 0; i < shapes.size(); ++i) {
        shapes[i] = planned->values[planned->outputValues[i]].dims;
    }
    return shapes;
}

} // namespace

Result<std::vector<std::byte>> exportOnnx(const graph::Graph& g) {
    onnx::ModelProto model;
    model.set_ir_version(kOnnxExportIrVersion);
    model.set_producer_name("vkface");
    onnx::OperatorSetIdProto* opset = model.add_opset_import();
    opset->set_domain("");
    opset->set_version(kOnnxExportOpset);
    for (const auto& [key, value] : g.metadata) {
        if (key == kOnnxBlendshapeNames) {
            return makeError(fmt::format("the graph's metadata has '{}' of its own; export writes it from '{}'",
                                         kOnnxBlendshapeNames, graph::kMetaOutputNames));
        }
        onnx::StringStringEntryProto* entry = model.add_metadata_props();
        entry->set_key(key);
        entry->set_value(value);
    }
    if (auto names = g.metadata.find(graph::kMetaOutputNames); names != g.metadata.end()) {
        onnx::StringStringEntryProto* entry = model.add_metadata_props();
        entry->set_key(kOnnxBlendshapeNames);
        entry->set_value(nlohmann::json(graph::splitNames(names->second)).dump());
    }
    onnx::GraphProto* og = model.mutable_graph();
    og->set_name(g.name);
    for (const graph::ValueInfo& in : g.inputs) {
        writeValueInfo(in, /* isInput= */ true, *og->add_input());
    }
    const std::vector<std::vector<std::int64_t>> shapes = outputShapes(g);
    for (std::size_t i = 0; i < g.outputs.size(); ++i) {
        graph::ValueInfo out = g.outputs[i];
        if (out.dims.empty()) {
            out.dims = shapes[i];
        }
        writeValueInfo(out, /* isInput= */ false, *og->add_output());
    }
    for (const auto& [name, data] : g.initializers) {
        VKFACE_TRY(writeTensor(name, data, *og->add_initializer()));
    }
    for (const graph::Node& n : g.nodes) {
        onnx::NodeProto* on = og->add_node();
        on->set_name(n.name);
        on->set_op_type(n.op);
        for (const std::string& in : n.inputs) {
            on->add_input(in);
        }
        for (const std::string& out : n.outputs) {
            on->add_output(out);
        }
        for (const auto& [name, value] : n.attributes) {
            writeAttribute(name, value, *on->add_attribute());
        }
    }
    const std::size_t size = model.ByteSizeLong();
    if (size > static_cast<std::size_t>(INT_MAX)) {
        return makeError(fmt::format("the model would be {} bytes, over the 2 GiB that one ONNX file holds", size));
    }
    std::vector<std::byte> bytes(size);
    if (!model.SerializeToArray(bytes.data(), static_cast<int>(size))) {
        return makeError("serializing the ONNX model failed");
    }
    return bytes;
}

Result<void> saveOnnx(const graph::Graph& graph, const std::filesystem::path& path) {
    const std::string where = fmt::format("saving {}", path.string());
    Result<std::vector<std::byte>> bytes = exportOnnx(graph);
    if (!bytes) {
        return std::move(bytes).error().context(where);
    }
    if (Result<void> written = replaceFile(path, *bytes); !written) {
        return std::move(written).error().context(where);
    }
    return {};
}

} // namespace vkface
