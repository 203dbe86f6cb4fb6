#include "engine/onnx.hpp"

#include "engine/layer.hpp"

#include <onnx/onnx_pb.h>

#include <bit>
#include <climits>
#include <cmath>
#include <cstring>
#include <fmt/format.h>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>

namespace vkface {

namespace {

// Raw tensor bytes are little-endian; they are decoded with memcpy.
static_assert(std::endian::native == std::endian::little, "ONNX raw_data decoding assumes a little-endian host");

// The engine cannot allocate a tensor past 2^31 elements; nothing larger is worth reading.
constexpr std::uint64_t kMaxElements = 1ull << 31;

// The ops some op kind lowers (engine/layer.hpp), and Constant, which the importer folds into initializers.
std::string supportedOps() {
    return supportedOnnxOps() + ", Constant";
}

std::string typeName(int type) {
    const std::string& name = onnx::TensorProto_DataType_IsValid(type)
                                  ? onnx::TensorProto_DataType_Name(static_cast<onnx::TensorProto_DataType>(type))
                                  : std::string();
    return name.empty() ? fmt::format("unknown ({})", type) : name;
}

template <class Dims>
std::string shapeText(const Dims& dims) {
    std::string s = "[";
    for (int i = 0; i < static_cast<int>(dims.size()); ++i) {
        s += (i ? "x" : "") + std::to_string(dims[i]);
    }
    return s + "]";
}

// The element count of `dims`, refusing negative sizes and products past kMaxElements (or overflowing).
template <class Dims>
Result<std::uint64_t> elementCount(const std::string& what, const Dims& dims) {
    std::uint64_t n = 1;
    for (std::int64_t d : dims) {
        if (d < 0) {
            return makeError(fmt::format("{} has a negative dimension in its shape {}", what, shapeText(dims)));
        }
        const auto u = static_cast<std::uint64_t>(d);
        if (u > kMaxElements || (u != 0 && n > kMaxElements / u)) {
            return makeError(fmt::format("{} has the shape {}, more than the 2^31 elements vkface handles (a corrupt "
                                         "model?)",
                                         what, shapeText(dims)));
        }
        n *= u;
    }
    return n;
}

float halfToFloat(std::uint16_t h) {
    const std::uint32_t sign = std::uint32_t(h & 0x8000u) << 16;
    std::uint32_t exponent = (h >> 10) & 0x1fu;
    std::uint32_t mantissa = h & 0x3ffu;
    std::uint32_t bits;
    if (exponent == 0x1f) {
        bits = sign | 0x7f800000u | (mantissa << 13); // infinity or NaN
    } else if (exponent != 0) {
        bits = sign | ((exponent + 112) << 23) | (mantissa << 13);
    } else if (mantissa == 0) {
        bits = sign;
    } else { // subnormal: normalize
        exponent = 113;
        while ((mantissa & 0x400u) == 0) {
            mantissa <<= 1;
            --exponent;
        }
        bits = sign | (exponent << 23) | ((mantissa & 0x3ffu) << 13);
    }
    return std::bit_cast<float>(bits);
}

// The elements of `t` as Stored: from raw_data when present, else from the typed field.
template <class Stored, class Field>
Result<std::vector<Stored>> elements(const onnx::TensorProto& t, const std::string& what, std::uint64_t count,
                                     const Field& typed) {
    std::vector<Stored> out;
    if (t.has_raw_data()) {
        const std::string& raw = t.raw_data();
        if (raw.size() != count * sizeof(Stored)) {
            return makeError(fmt::format("{} of shape {} need {} bytes of {} data but the file holds {} (a "
                                         "truncated or corrupt model?)",
                                         what, shapeText(t.dims()), count * sizeof(Stored), typeName(t.data_type()),
                                         raw.size()));
        }
        out.resize(count);
        if (count != 0) {
            std::memcpy(out.data(), raw.data(), raw.size());
        }
        return out;
    }
    if (static_cast<std::uint64_t>(typed.size()) != count) {
        return makeError(fmt::format("{} of shape {} need {} values but the file holds {} (a truncated or corrupt "
                                     "model?)",
                                     what, shapeText(t.dims()), count, typed.size()));
    }
    out.reserve(count);
    for (const auto& v : typed) {
        out.push_back(static_cast<Stored>(v));
    }
    return out;
}

Result<graph::TensorData> readTensor(const onnx::TensorProto& t, const std::string& tensorName) {
    const std::string what = fmt::format("weights '{}'", tensorName);
    if (t.data_location() == onnx::TensorProto_DataLocation_EXTERNAL || t.external_data_size() > 0) {
        return makeError(fmt::format("{} are stored in a separate file, which vkface does not read; save the model "
                                     "with its weights inside it",
                                     what));
    }
    if (t.has_segment()) {
        return makeError(fmt::format("{} are split into segments, which vkface does not read", what));
    }
    VKFACE_ASSIGN(const std::uint64_t count, elementCount(what, t.dims()));
    graph::TensorData d;
    d.dims.assign(t.dims().begin(), t.dims().end());
    switch (t.data_type()) {
    case onnx::TensorProto_DataType_FLOAT: {
        VKFACE_ASSIGN(d.values, elements<float>(t, what, count, t.float_data()));
        return d;
    }
    case onnx::TensorProto_DataType_FLOAT16: {
        // Stored as 16-bit patterns, in the low bits of int32_data when not raw; widening is exact.
        VKFACE_ASSIGN(std::vector<std::uint16_t> half, elements<std::uint16_t>(t, what, count, t.int32_data()));
        d.values.reserve(half.size());
        for (std::uint16_t h : half) {
            d.values.push_back(halfToFloat(h));
        }
        return d;
    }
    case onnx::TensorProto_DataType_DOUBLE: {
        VKFACE_ASSIGN(std::vector<double> wide, elements<double>(t, what, count, t.double_data()));
        d.values.reserve(wide.size());
        for (std::size_t i = 0; i < wide.size(); ++i) {
            if (std::isfinite(wide[i]) && std::abs(wide[i]) > double(std::numeric_limits<float>::max())) {
                return makeError(fmt::format("{} hold {} at element {}, beyond the range of float32, in which "
                                             "vkface computes",
                                             what, wide[i], i));
            }
            d.values.push_back(static_cast<float>(wide[i]));
        }
        return d;
    }
    case onnx::TensorProto_DataType_INT64: {
        d.isInteger = true;
        VKFACE_ASSIGN(d.ints, elements<std::int64_t>(t, what, count, t.int64_data()));
        return d;
    }
    case onnx::TensorProto_DataType_INT32: {
        d.isInteger = true;
        VKFACE_ASSIGN(std::vector<std::int32_t> narrow, elements<std::int32_t>(t, what, count, t.int32_data()));
        d.ints.assign(narrow.begin(), narrow.end());
        return d;
    }
    default:
        return makeError(fmt::format("{} have the element type {}, which vkface does not read (it reads FLOAT, "
                                     "FLOAT16, DOUBLE, INT64 and INT32)",
                                     what, typeName(t.data_type())));
    }
}

std::string nodeText(const onnx::NodeProto& n, const std::string& name) {
    return fmt::format("node '{}' ({})", name, n.op_type());
}

Result<graph::Attribute> readAttribute(const onnx::AttributeProto& a, const onnx::NodeProto& n,
                                       const std::string& nodeName) {
    const std::string where = fmt::format("{}: attribute '{}'", nodeText(n, nodeName), a.name());
    if (!a.ref_attr_name().empty()) {
        return makeError(fmt::format("{} refers to a function's attribute, which vkface does not support", where));
    }
    auto type = a.type();
    if (type == onnx::AttributeProto_AttributeType_UNDEFINED) {
        // Models from before IR version 2 leave the type out; it follows from the field that is set.
        if (a.has_f()) {
            type = onnx::AttributeProto_AttributeType_FLOAT;
        } else if (a.has_i()) {
            type = onnx::AttributeProto_AttributeType_INT;
        } else if (a.has_s()) {
            type = onnx::AttributeProto_AttributeType_STRING;
        } else if (a.ints_size() > 0) {
            type = onnx::AttributeProto_AttributeType_INTS;
        } else if (a.floats_size() > 0) {
            type = onnx::AttributeProto_AttributeType_FLOATS;
        } else {
            return makeError(fmt::format("{} has no type and no value", where));
        }
    }
    switch (type) {
    case onnx::AttributeProto_AttributeType_INT:
        return graph::Attribute(std::int64_t(a.i()));
    case onnx::AttributeProto_AttributeType_FLOAT:
        return graph::Attribute(a.f());
    case onnx::AttributeProto_AttributeType_STRING:
        return graph::Attribute(a.s());
    case onnx::AttributeProto_AttributeType_INTS:
        return graph::Attribute(std::vector<std::int64_t>(a.ints().begin(), a.ints().end()));
    case onnx::AttributeProto_AttributeType_FLOATS:
        return graph::Attribute(std::vector<float>(a.floats().begin(), a.floats().end()));
    default: {
        const std::string& name = onnx::AttributeProto_AttributeType_IsValid(type)
                                      ? onnx::AttributeProto_AttributeType_Name(type)
                                      : std::string();
        return makeError(fmt::format("{} is of type {}, which vkface cannot carry (it handles INT, FLOAT, STRING, "
                                     "INTS and FLOATS)",
                                     where, name.empty() ? std::to_string(int(type)) : name));
    }
    }
}

// A Constant node's value, as the initializer named by its output.
Result<graph::TensorData> readConstant(const onnx::NodeProto& n, const std::string& nodeName) {
    const std::string where = nodeText(n, nodeName);
    if (n.input_size() != 0 || n.output_size() != 1 || n.output(0).empty()) {
        return makeError(fmt::format("{} must have no inputs and one named output", where));
    }
    if (n.attribute_size() != 1) {
        return makeError(fmt::format("{} must have exactly one value attribute, not {}", where, n.attribute_size()));
    }
    const onnx::AttributeProto& a = n.attribute(0);
    graph::TensorData d;
    if (a.name() == "value") {
        if (!a.has_t()) {
            return makeError(fmt::format("{}: attribute 'value' holds no tensor", where));
        }
        return readTensor(a.t(), n.output(0));
    }
    if (a.name() == "value_float") {
        d.values = {a.f()};
    } else if (a.name() == "value_floats") {
        d.dims = {a.floats_size()};
        d.values.assign(a.floats().begin(), a.floats().end());
    } else if (a.name() == "value_int") {
        d.isInteger = true;
        d.ints = {a.i()};
    } else if (a.name() == "value_ints") {
        d.isInteger = true;
        d.dims = {a.ints_size()};
        d.ints.assign(a.ints().begin(), a.ints().end());
    } else {
        return makeError(fmt::format("{}: attribute '{}' is not supported (vkface reads value, value_float, "
                                     "value_floats, value_int and value_ints)",
                                     where, a.name()));
    }
    return d;
}

// A graph input (which needs every size past the batch) or output (whose sizes are informative).
Result<graph::ValueInfo> readValueInfo(const onnx::ValueInfoProto& v, bool isInput) {
    const char* role = isInput ? "input" : "output";
    if (v.name().empty()) {
        return makeError(fmt::format("a graph {} has no name", role));
    }
    if (!v.has_type() || !v.type().has_tensor_type()) {
        return makeError(fmt::format("graph {} '{}' is not a tensor", role, v.name()));
    }
    const onnx::TypeProto_Tensor& t = v.type().tensor_type();
    if (t.elem_type() != onnx::TensorProto_DataType_FLOAT) {
        return makeError(fmt::format("graph {} '{}' has the element type {}; vkface networks take and give FLOAT "
                                     "(float32) tensors",
                                     role, v.name(), typeName(t.elem_type())));
    }
    graph::ValueInfo info;
    info.name = v.name();
    if (!t.has_shape()) {
        if (isInput) {
            return makeError(fmt::format("graph input '{}' has no shape; vkface needs its sizes (export the model "
                                         "with a fixed input size)",
                                         v.name()));
        }
        return info;
    }
    std::vector<std::int64_t> dims;
    for (int i = 0; i < t.shape().dim_size(); ++i) {
        const onnx::TensorShapeProto_Dimension& d = t.shape().dim(i);
        if (i == 0) {
            dims.push_back(d.has_dim_value() && d.dim_value() > 0 ? d.dim_value() : 1);
        } else if (d.has_dim_value()) {
            dims.push_back(d.dim_value());
        } else if (isInput) {
            return makeError(fmt::format("graph input '{}' has the symbolic size '{}' in dimension {}; every "
                                         "dimension but the batch must be fixed (export the model with a fixed "
                                         "input size)",
                                         v.name(), d.dim_param(), i));
        } else {
            return info; // an output whose size the engine infers
        }
    }
    VKFACE_TRY(elementCount(fmt::format("graph {} '{}'", role, v.name()), dims));
    info.dims = std::move(dims);
    return info;
}

Result<void> checkOpsets(const onnx::ModelProto& model) {
    std::int64_t version = -1;
    for (const onnx::OperatorSetIdProto& o : model.opset_import()) {
        if (o.domain().empty() || o.domain() == "ai.onnx") {
            version = o.version();
        }
    }
    if (version < 0) {
        return makeError("the model does not say which ai.onnx opset it uses (no opset_import); it was not written "
                         "by a standard ONNX exporter");
    }
    if (version < kOnnxMinOpset || version > kOnnxMaxOpset) {
        return makeError(fmt::format("the model uses ai.onnx opset {}; vkface reads opsets {} to {} (re-export it "
                                     "with opset {})",
                                     version, kOnnxMinOpset, kOnnxMaxOpset, kOnnxExportOpset));
    }
    return {};
}

// Names for nodes that have none, distinct from every name in the file.
std::vector<std::string> nodeNames(const onnx::GraphProto& g) {
    std::set<std::string> taken;
    for (const onnx::NodeProto& n : g.node()) {
        taken.insert(n.name());
    }
    std::vector<std::string> names;
    for (int i = 0; i < g.node_size(); ++i) {
        std::string name = g.node(i).name();
        if (name.empty()) {
            const std::string base = fmt::format("{}_{}", g.node(i).op_type(), i);
            name = base;
            for (int k = 1; taken.count(name); ++k) {
                name = fmt::format("{}_{}", base, k);
            }
            taken.insert(name);
        }
        names.push_back(std::move(name));
    }
    return names;
}

Result<graph::Node> readNode(const onnx::NodeProto& n, const std::string& name) {
    const std::string where = nodeText(n, name);
    if (!n.domain().empty() && n.domain() != "ai.onnx") {
        return makeError(fmt::format("node '{}': the op '{}' of domain '{}' is not supported by vkface (supported: "
                                     "ai.onnx {})",
                                     name, n.op_type(), n.domain(), supportedOps()));
    }
    if (!opKindForOnnx(n.op_type())) {
        return makeError(fmt::format("node '{}': the op '{}' is not supported by vkface (supported: {})", name,
                                     n.op_type(), supportedOps()));
    }
    graph::Node node;
    node.name = name;
    node.op = n.op_type();
    node.inputs.assign(n.input().begin(), n.input().end());
    node.outputs.assign(n.output().begin(), n.output().end());
    while (!node.outputs.empty() && node.outputs.back().empty()) {
        node.outputs.pop_back(); // omitted optional outputs (a Dropout's mask)
    }
    for (const onnx::AttributeProto& a : n.attribute()) {
        if (a.name().empty()) {
            return makeError(fmt::format("{} has an attribute without a name", where));
        }
        VKFACE_ASSIGN(graph::Attribute value, readAttribute(a, n, name));
        if (!node.attributes.emplace(a.name(), std::move(value)).second) {
            return makeError(fmt::format("{}: attribute '{}' appears twice", where, a.name()));
        }
    }
    return node;
}

Result<void> addInitializer(graph::Graph& g, const std::string& name, graph::TensorData data) {
    if (name.empty()) {
        return makeError("the model has weights without a name");
    }
    if (!g.initializers.emplace(name, std::move(data)).second) {
        return makeError(fmt::format("the weights '{}' are defined twice", name));
    }
    return {};
}

Result<graph::Graph> readGraph(const onnx::GraphProto& og) {
    graph::Graph g;
    g.name = og.name();
    if (og.sparse_initializer_size() > 0) {
        return makeError(fmt::format("the weights '{}' are sparse, which vkface does not read; store them dense",
                                     og.sparse_initializer(0).values().name()));
    }
    for (const onnx::TensorProto& t : og.initializer()) {
        if (t.name().empty()) {
            return makeError("the model has weights without a name");
        }
        VKFACE_ASSIGN(graph::TensorData data, readTensor(t, t.name()));
        VKFACE_TRY(addInitializer(g, t.name(), std::move(data)));
    }
    const std::vector<std::string> names = nodeNames(og);
    for (int i = 0; i < og.node_size(); ++i) {
        const onnx::NodeProto& n = og.node(i);
        if (n.op_type() == "Constant" && (n.domain().empty() || n.domain() == "ai.onnx")) {
            VKFACE_ASSIGN(graph::TensorData data, readConstant(n, names[i]));
            VKFACE_TRY(addInitializer(g, n.output(0), std::move(data)));
            continue;
        }
        VKFACE_ASSIGN(graph::Node node, readNode(n, names[i]));
        g.nodes.push_back(std::move(node));
    }
    for (const onnx::ValueInfoProto& v : og.input()) {
        if (g.initializers.count(v.name())) {
            continue; // an initializer listed as an input too, as before IR version 4
        }
        VKFACE_ASSIGN(graph::ValueInfo info, readValueInfo(v, /* isInput= */ true));
        g.inputs.push_back(std::move(info));
    }
    for (const onnx::ValueInfoProto& v : og.output()) {
        VKFACE_ASSIGN(graph::ValueInfo info, readValueInfo(v, /* isInput= */ false));
        g.outputs.push_back(std::move(info));
    }
    return g;
}

} // namespace

namespace {

// blendshape_names (onnx.hpp) into vkface.output_names.
Result<void> readBlendshapeNames(std::map<std::string, std::string>& metadata) {
    auto found = metadata.find(kOnnxBlendshapeNames);
    if (found == metadata.end()) {
        return {};
    }
    std::vector<std::string> names;
    try {
        names = nlohmann::json::parse(found->second).get<std::vector<std::string>>();
    } catch (const nlohmann::json::exception&) {
        return makeError(fmt::format("the metadata '{}' must be a JSON array of strings, such as [\"jawOpen\"]",
                                     kOnnxBlendshapeNames));
    }
    for (const std::string& name : names) {
        if (name.empty() || name.find(',') != std::string::npos) {
            return makeError(fmt::format("the metadata '{}' holds the name '{}'; names must be non-empty and have no "
                                         "comma",
                                         kOnnxBlendshapeNames, name));
        }
    }
    const std::string joined = graph::joinNames(names);
    metadata.erase(found);
    auto [ours, added] = metadata.emplace(graph::kMetaOutputNames, joined);
    if (!added && ours->second != joined) {
        return makeError(fmt::format("the metadata '{}' ({}) and '{}' ({}) name different outputs",
                                     kOnnxBlendshapeNames, joined, graph::kMetaOutputNames, ours->second));
    }
    return {};
}

} // namespace

Result<graph::Graph> importOnnx(std::span<const std::byte> bytes) {
    if (bytes.empty()) {
        return makeError("the model is empty (0 bytes)");
    }
    if (bytes.size() > static_cast<std::size_t>(INT_MAX)) {
        return makeError(fmt::format("the model is {} bytes; an ONNX file holds at most 2 GiB", bytes.size()));
    }
    onnx::ModelProto model;
    if (!model.ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) {
        return makeError("the data is not an ONNX model, or the model is truncated or corrupt (it does not parse "
                         "as an ONNX ModelProto)");
    }
    if (!model.has_graph()) {
        return makeError("the model has no graph (not an ONNX model, or a damaged one)");
    }
    VKFACE_TRY(checkOpsets(model));
    VKFACE_ASSIGN(graph::Graph g, readGraph(model.graph()));
    for (const onnx::StringStringEntryProto& entry : model.metadata_props()) {
        if (!g.metadata.emplace(entry.key(), entry.value()).second) {
            return makeError(fmt::format("the metadata key '{}' appears twice", entry.key()));
        }
    }
    VKFACE_TRY(readBlendshapeNames(g.metadata));
    return g;
}

Result<graph::Graph> loadOnnx(const std::filesystem::path& path) {
    const std::string where = fmt::format("loading {}", path.string());
    std::error_code ec;
    const auto status = std::filesystem::status(path, ec);
    if (ec || !std::filesystem::exists(status)) {
        return makeError("the file does not exist").context(where);
    }
    if (std::filesystem::is_directory(status)) {
        return makeError("it is a directory, not an ONNX model file").context(where);
    }
    std::ifstream file(path, std::ios::binary);
    if (!file) {
        return makeError(fmt::format("cannot open it: {}", std::strerror(errno))).context(where);
    }
    std::vector<std::byte> bytes;
    char chunk[1 << 16];
    // Read to the end rather than trusting file_size(), which a pipe or a special file does not have.
    while (file.read(chunk, sizeof chunk) || file.gcount() > 0) {
        const auto got = static_cast<std::size_t>(file.gcount());
        if (bytes.size() + got > static_cast<std::size_t>(INT_MAX)) {
            return makeError("the file is larger than 2 GiB, the most an ONNX file holds").context(where);
        }
        const auto* begin = reinterpret_cast<const std::byte*>(chunk);
        bytes.insert(bytes.end(), begin, begin + got);
    }
    if (file.bad()) {
        return makeError(fmt::format("reading failed: {}", std::strerror(errno))).context(where);
    }
    Result<graph::Graph> g = importOnnx(bytes);
    if (!g) {
        return std::move(g).error().context(where);
    }
    return g;
}

} // namespace vkface
