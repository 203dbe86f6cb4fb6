#include "engine/network.hpp"
#include "engine/onnx.hpp"
#include "tests/engine/onnx_fixtures.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/graph_builder.hpp"
#include "tests/support/graph_reference.hpp"

#include <cmath>
#include <functional>
#include <limits>

namespace vkface {
namespace {

using testing::GraphBuilder;

void addDims(onnx::ValueInfoProto& v, std::vector<std::variant<std::int64_t, std::string>> dims) {
    auto* t = v.mutable_type()->mutable_tensor_type();
    t->set_elem_type(onnx::TensorProto_DataType_FLOAT);
    for (const auto& d : dims) {
        auto* dim = t->mutable_shape()->add_dim();
        if (const auto* value = std::get_if<std::int64_t>(&d)) {
            dim->set_dim_value(*value);
        } else {
            dim->set_dim_param(std::get<std::string>(d));
        }
    }
}

onnx::NodeProto& addNode(onnx::GraphProto& g, const std::string& op, const std::string& name,
                         std::vector<std::string> inputs, std::vector<std::string> outputs) {
    onnx::NodeProto& n = *g.add_node();
    n.set_op_type(op);
    n.set_name(name);
    for (const std::string& in : inputs) {
        n.add_input(in);
    }
    for (const std::string& out : outputs) {
        n.add_output(out);
    }
    return n;
}

onnx::TensorProto floatTensor(const std::string& name, std::vector<std::int64_t> dims, std::vector<float> values) {
    onnx::TensorProto t;
    t.set_name(name);
    t.set_data_type(onnx::TensorProto_DataType_FLOAT);
    t.mutable_dims()->Add(dims.begin(), dims.end());
    t.mutable_float_data()->Add(values.begin(), values.end());
    return t;
}

// The forms other exporters write: Constant nodes of each kind, typed data fields, float16 and float64
// weights, an initializer listed as an input, nodes without names, an omitted optional output, an attribute
// without its type, a symbolic batch and a symbolic output size.
onnx::ModelProto otherExportersStyle() {
    onnx::ModelProto m;
    m.set_ir_version(3);
    m.add_opset_import()->set_version(11);
    onnx::GraphProto& g = *m.mutable_graph();
    g.set_name("other_style");
    addDims(*g.add_input(), {std::string("N"), 2, 3, 4});
    g.mutable_input(0)->set_name("x");
    addDims(*g.add_input(), {24, 5});
    g.mutable_input(1)->set_name("w");
    *g.add_initializer() = floatTensor("w", {24, 5}, testing::randomUniform(120, -0.3f, 0.3f, 4));

    onnx::NodeProto& shape = addNode(g, "Constant", "", {}, {"shape"});
    onnx::AttributeProto& value = *shape.add_attribute();
    value.set_name("value");
    value.set_type(onnx::AttributeProto_AttributeType_TENSOR);
    value.mutable_t()->set_data_type(onnx::TensorProto_DataType_INT64);
    value.mutable_t()->add_dims(2);
    value.mutable_t()->add_int64_data(0);
    value.mutable_t()->add_int64_data(-1);
    addNode(g, "Reshape", "", {"x", "shape"}, {"flat"});
    addNode(g, "MatMul", "mm", {"flat", "w"}, {"m"});
    onnx::NodeProto& bias = addNode(g, "Constant", "bias_constant", {}, {"bias"});
    bias.add_attribute()->set_name("value_floats");
    bias.mutable_attribute(0)->set_type(onnx::AttributeProto_AttributeType_FLOATS);
    for (float f : {0.5f, -0.25f, 0.125f, 1.0f, -1.0f}) {
        bias.mutable_attribute(0)->add_floats(f);
    }
    addNode(g, "Add", "", {"m", "bias"}, {"lin"});
    onnx::NodeProto& half = addNode(g, "Constant", "", {}, {"half"});
    half.add_attribute()->set_name("value_float");
    half.mutable_attribute(0)->set_type(onnx::AttributeProto_AttributeType_FLOAT);
    half.mutable_attribute(0)->set_f(0.5f);
    addNode(g, "Mul", "", {"lin", "half"}, {"scaled"});

    onnx::TensorProto& h16 = *g.add_initializer();
    h16.set_name("h16");
    h16.set_data_type(onnx::TensorProto_DataType_FLOAT16);
    h16.add_dims(5);
    const std::uint16_t halves[] = {0x3c00, 0xc000, 0x0001, 0x7bff, 0x3555}; // 1, -2, 2^-24, 65504, 0.33325...
    h16.set_raw_data(halves, sizeof halves);
    addNode(g, "Add", "", {"scaled", "h16"}, {"a2"});
    onnx::TensorProto& d64 = *g.add_initializer();
    d64.set_name("d64");
    d64.set_data_type(onnx::TensorProto_DataType_DOUBLE);
    d64.add_dims(1);
    d64.add_dims(5);
    for (double d : {0.1, -0.2, 0.3, 1e-3, 2.0}) {
        d64.add_double_data(d);
    }
    addNode(g, "Mul", "", {"a2", "d64"}, {"m2"});
    addNode(g, "Dropout", "", {"m2"}, {"dropped", ""});
    onnx::NodeProto& flatten = addNode(g, "Flatten", "flatten", {"dropped"}, {"f"});
    flatten.add_attribute()->set_name("axis");
    flatten.mutable_attribute(0)->set_i(1); // no type, as before IR version 2
    addNode(g, "Identity", "", {"f"}, {"y"});
    g.add_output()->set_name("y");
    addDims(*g.mutable_output(0), {std::string("N"), 5});
    g.add_output()->set_name("lin");
    addDims(*g.mutable_output(1), {std::string("N"), std::string("features")});
    return m;
}

class OnnxImport : public testing::DeviceTest {};

TEST_F(OnnxImport, ReadsWhatOtherExportersWriteAndRunsIt) {
    auto imported = importOnnx(testing::toBytes(otherExportersStyle()));
    ASSERT_TRUE(imported) << imported.error().message;
    graph::Graph g = std::move(imported).value();
    ASSERT_EQ(g.inputs.size(), 1u) << "an initializer listed as an input is not an input";
    EXPECT_EQ(g.inputs[0].name, "x");
    EXPECT_EQ(g.inputs[0].dims, (std::vector<std::int64_t>{1, 2, 3, 4}));
    ASSERT_EQ(g.outputs.size(), 2u);
    EXPECT_EQ(g.outputs[0].dims, (std::vector<std::int64_t>{1, 5}));
    EXPECT_TRUE(g.outputs[1].dims.empty()) << "a symbolic size past the batch is left to the engine";

    ASSERT_EQ(g.nodes.size(), 9u) << "Constant nodes become initializers";
    EXPECT_EQ(g.nodes[0].name, "Reshape_1");
    EXPECT_EQ(g.nodes[1].name, "mm");
    EXPECT_EQ(g.nodes[2].name, "Add_4");
    EXPECT_EQ(g.nodes[6].op, "Dropout");
    EXPECT_EQ(g.nodes[6].outputs, std::vector<std::string>{"dropped"}) << "the omitted mask output is dropped";
    EXPECT_EQ(g.nodes[7].getInt("axis", 0).value(), 1);

    const graph::TensorData& shape = g.initializers.at("shape");
    EXPECT_TRUE(shape.isInteger);
    EXPECT_EQ(shape.ints, (std::vector<std::int64_t>{0, -1}));
    EXPECT_EQ(g.initializers.at("bias").values, (std::vector<float>{0.5f, -0.25f, 0.125f, 1.0f, -1.0f}));
    EXPECT_TRUE(g.initializers.at("half").dims.empty());
    EXPECT_EQ(g.initializers.at("half").values, std::vector<float>{0.5f});
    EXPECT_EQ(g.initializers.at("h16").values,
              (std::vector<float>{1.0f, -2.0f, std::ldexp(1.0f, -24), 65504.0f, 0.333251953125f}))
        << "float16 widens exactly";
    EXPECT_EQ(g.initializers.at("d64").values, (std::vector<float>{0.1f, -0.2f, 0.3f, 1e-3f, 2.0f}))
        << "float64 rounds to the nearest float32";

    ASSERT_TRUE(g.validate());
    NetworkOptions options;
    options.batch = 2;
    auto net = Network::create(device(), g, options);
    ASSERT_TRUE(net) << net.error().message;
    const std::vector<float> x = testing::randomUniform(2 * 24, -1.0f, 1.0f, 8);
    ASSERT_TRUE((*net)->setInput("x", x));
    ASSERT_TRUE((*net)->run());
    const auto ref = testing::runGraphReference(g, 2, {{"x", x}});
    for (const char* out : {"y", "lin"}) {
        auto y = (*net)->readOutput(out);
        ASSERT_TRUE(y);
        EXPECT_MATCHES_REFERENCE(*y, ref.at(out), 1e-5);
    }
}

TEST(OnnxImportBatch, AFixedBatchSizeIsKept) {
    onnx::ModelProto m = otherExportersStyle();
    m.mutable_graph()
        ->mutable_input(0)
        ->mutable_type()
        ->mutable_tensor_type()
        ->mutable_shape()
        ->mutable_dim(0)
        ->set_dim_value(8);
    auto g = importOnnx(testing::toBytes(m));
    ASSERT_TRUE(g) << g.error().message;
    EXPECT_EQ(g->inputs[0].dims[0], 8);
}

TEST(OnnxImportWeights, NonFiniteWeightsImportAndFailValidation) {
    for (float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
        onnx::ModelProto m = otherExportersStyle();
        testing::initializerOf(m, "w").set_float_data(17, bad);
        auto g = importOnnx(testing::toBytes(m));
        ASSERT_TRUE(g) << g.error().message;
        auto valid = g->validate();
        ASSERT_FALSE(valid);
        EXPECT_NE(valid.error().message.find("weights 'w' contain a non-finite value"), std::string::npos)
            << valid.error().message;
        EXPECT_NE(valid.error().message.find("at element 17"), std::string::npos) << valid.error().message;
    }
}

// Any strict prefix of a model (here one without metadata, whose last field is the opset) is an error.
TEST(OnnxImportErrors, EveryTruncationIsAnError) {
    const std::vector<std::byte> whole = testing::toBytes(otherExportersStyle());
    for (std::size_t size = 0; size < whole.size(); size += 3) {
        auto g = importOnnx(std::span(whole).first(size));
        EXPECT_FALSE(g) << "a model cut to " << size << " of " << whole.size() << " bytes imported";
    }
}

// A small valid model ("x" -> MatMul "matmul" -> Add "bias" -> Relu "relu" -> "y") to break in one way.
onnx::ModelProto small() {
    GraphBuilder b;
    b.input("x", {1, 4});
    b.node("MatMul", "matmul", {"x", b.weights("w", {4, 3}, 1.0f)}, {"mm"});
    b.node("Add", "bias", {"mm", b.weights("b", {3}, 1.0f)}, {"lin"});
    b.node("Relu", "relu", {"lin"}, {"y"});
    return testing::toProto(b.output("y").build());
}

struct BadModel {
    std::string name;
    std::function<void(onnx::ModelProto&)> edit;
    std::string message;
};

class OnnxImportErrorsTest : public ::testing::TestWithParam<BadModel> {};

TEST_P(OnnxImportErrorsTest, AreClearAndNameWhatIsWrong) {
    onnx::ModelProto m = small();
    GetParam().edit(m);
    auto g = importOnnx(testing::toBytes(m));
    ASSERT_FALSE(g) << "the model imported";
    EXPECT_NE(g.error().message.find(GetParam().message), std::string::npos) << g.error().message;
}

onnx::AttributeProto& addAttribute(onnx::ModelProto& m, const std::string& node, const std::string& name,
                                   onnx::AttributeProto_AttributeType type) {
    onnx::AttributeProto& a = *testing::nodeOf(m, node).add_attribute();
    a.set_name(name);
    a.set_type(type);
    return a;
}

void setDims(onnx::TensorProto& t, std::vector<std::int64_t> dims) {
    t.clear_dims();
    t.mutable_dims()->Add(dims.begin(), dims.end());
}

using onnx::AttributeProto_AttributeType_GRAPH;
using onnx::AttributeProto_AttributeType_INT;
using onnx::AttributeProto_AttributeType_SPARSE_TENSOR;
using onnx::AttributeProto_AttributeType_TENSOR;
using onnx::AttributeProto_AttributeType_UNDEFINED;
constexpr std::int64_t kHuge = std::numeric_limits<std::int64_t>::max();

std::vector<BadModel> badModels() {
    std::vector<BadModel> v;
    auto add = [&](std::string name, std::function<void(onnx::ModelProto&)> edit, std::string message) {
        v.push_back({std::move(name), std::move(edit), std::move(message)});
    };
    add(
        "no_graph", [](auto& m) { m.clear_graph(); }, "the model has no graph");
    add(
        "no_opset", [](auto& m) { m.clear_opset_import(); }, "does not say which ai.onnx opset");
    add(
        "opset_too_new", [](auto& m) { m.mutable_opset_import(0)->set_version(99); }, "opset 99; vkface reads");
    add(
        "unsupported_op", [](auto& m) { testing::nodeOf(m, "relu").set_op_type("Softmax"); },
        "node 'relu': the op 'Softmax' is not supported by vkface");
    add(
        "custom_domain", [](auto& m) { testing::nodeOf(m, "relu").set_domain("com.example"); },
        "node 'relu': the op 'Relu' of domain 'com.example' is not supported");
    add(
        "uint8_weights",
        [](auto& m) { testing::initializerOf(m, "w").set_data_type(onnx::TensorProto_DataType_UINT8); },
        "weights 'w' have the element type UINT8, which vkface does not read");
    add(
        "bfloat16_weights",
        [](auto& m) { testing::initializerOf(m, "w").set_data_type(onnx::TensorProto_DataType_BFLOAT16); },
        "element type BFLOAT16");
    add(
        "unknown_element_type", [](auto& m) { testing::initializerOf(m, "w").set_data_type(77); },
        "element type unknown (77)");
    add(
        "tensor_attribute",
        [](auto& m) { addAttribute(m, "relu", "extra", AttributeProto_AttributeType_TENSOR).mutable_t(); },
        "node 'relu' (Relu): attribute 'extra' is of type TENSOR, which vkface cannot carry");
    add(
        "graph_attribute", [](auto& m) { addAttribute(m, "bias", "body", AttributeProto_AttributeType_GRAPH); },
        "node 'bias' (Add): attribute 'body' is of type GRAPH");
    add(
        "sparse_attribute", [](auto& m) { addAttribute(m, "bias", "s", AttributeProto_AttributeType_SPARSE_TENSOR); },
        "attribute 's' is of type SPARSE_TENSOR");
    add(
        "function_attribute",
        [](auto& m) { addAttribute(m, "relu", "alpha", AttributeProto_AttributeType_INT).set_ref_attr_name("a"); },
        "attribute 'alpha' refers to a function's attribute");
    add(
        "untyped_empty_attribute",
        [](auto& m) { addAttribute(m, "relu", "odd", AttributeProto_AttributeType_UNDEFINED); },
        "attribute 'odd' has no type and no value");
    add(
        "repeated_attribute",
        [](auto& m) {
            addAttribute(m, "relu", "k", AttributeProto_AttributeType_INT);
            addAttribute(m, "relu", "k", AttributeProto_AttributeType_INT);
        },
        "node 'relu' (Relu): attribute 'k' appears twice");
    add(
        "raw_data_too_short", [](auto& m) { testing::initializerOf(m, "w").mutable_raw_data()->resize(44); },
        "weights 'w' of shape [4x3] need 48 bytes of FLOAT data but the file holds 44");
    add(
        "float_data_too_short",
        [](auto& m) {
            onnx::TensorProto& w = testing::initializerOf(m, "w");
            w.clear_raw_data();
            w.add_float_data(1.0f);
        },
        "weights 'w' of shape [4x3] need 12 values but the file holds 1");
    add(
        "shape_bigger_than_data",
        [](auto& m) {
            setDims(testing::initializerOf(m, "b"), {3, 2});
        },
        "weights 'b' of shape [3x2] need 24 bytes");
    add(
        "two_to_the_40_elements",
        [](auto& m) {
            setDims(testing::initializerOf(m, "w"), {1 << 20, 1 << 20});
        },
        "weights 'w' has the shape [1048576x1048576], more than the 2^31 elements");
    add(
        "overflowing_dims",
        [](auto& m) {
            setDims(testing::initializerOf(m, "w"), {kHuge, kHuge, 4});
        },
        "more than the 2^31 elements");
    add(
        "negative_dim",
        [](auto& m) {
            setDims(testing::initializerOf(m, "w"), {4, -3});
        },
        "weights 'w' has a negative dimension");
    add(
        "double_beyond_float",
        [](auto& m) {
            onnx::TensorProto& b = testing::initializerOf(m, "b");
            b.clear_raw_data();
            b.set_data_type(onnx::TensorProto_DataType_DOUBLE);
            for (double d : {1.0, 1e300, 2.0}) {
                b.add_double_data(d);
            }
        },
        "weights 'b' hold 1e+300 at element 1, beyond the range of float32");
    add(
        "external_data",
        [](auto& m) {
            onnx::TensorProto& w = testing::initializerOf(m, "w");
            w.set_data_location(onnx::TensorProto_DataLocation_EXTERNAL);
            auto* e = w.add_external_data();
            e->set_key("location");
            e->set_value("weights.bin");
        },
        "weights 'w' are stored in a separate file");
    add(
        "sparse_initializer",
        [](auto& m) { m.mutable_graph()->add_sparse_initializer()->mutable_values()->set_name("sparse"); },
        "the weights 'sparse' are sparse");
    add(
        "duplicate_initializer",
        [](auto& m) { *m.mutable_graph()->add_initializer() = testing::initializerOf(m, "b"); },
        "the weights 'b' are defined twice");
    add(
        "constant_over_initializer",
        [](auto& m) {
            onnx::NodeProto& c = *m.mutable_graph()->add_node();
            c.set_op_type("Constant");
            c.add_output("b");
            c.add_attribute()->set_name("value_float");
            c.mutable_attribute(0)->set_f(1.0f);
        },
        "the weights 'b' are defined twice");
    add(
        "constant_of_strings",
        [](auto& m) {
            onnx::NodeProto& c = *m.mutable_graph()->add_node();
            c.set_op_type("Constant");
            c.set_name("words");
            c.add_output("s");
            c.add_attribute()->set_name("value_strings");
        },
        "node 'words' (Constant): attribute 'value_strings' is not supported");
    add(
        "constant_without_value",
        [](auto& m) {
            onnx::NodeProto& c = *m.mutable_graph()->add_node();
            c.set_op_type("Constant");
            c.set_name("nothing");
            c.add_output("s");
        },
        "node 'nothing' (Constant) must have exactly one value attribute, not 0");
    add(
        "symbolic_input_size",
        [](auto& m) {
            m.mutable_graph()
                ->mutable_input(0)
                ->mutable_type()
                ->mutable_tensor_type()
                ->mutable_shape()
                ->mutable_dim(1)
                ->set_dim_param("width");
        },
        "graph input 'x' has the symbolic size 'width' in dimension 1");
    add(
        "integer_input",
        [](auto& m) {
            m.mutable_graph()->mutable_input(0)->mutable_type()->mutable_tensor_type()->set_elem_type(
                onnx::TensorProto_DataType_INT64);
        },
        "graph input 'x' has the element type INT64; vkface networks take and give FLOAT");
    add(
        "input_without_shape",
        [](auto& m) { m.mutable_graph()->mutable_input(0)->mutable_type()->mutable_tensor_type()->clear_shape(); },
        "graph input 'x' has no shape");
    add(
        "input_not_a_tensor", [](auto& m) { m.mutable_graph()->mutable_input(0)->clear_type(); },
        "graph input 'x' is not a tensor");
    add(
        "huge_input",
        [](auto& m) {
            auto* shape = m.mutable_graph()->mutable_input(0)->mutable_type()->mutable_tensor_type()->mutable_shape();
            shape->mutable_dim(1)->set_dim_value(1 << 30);
            shape->add_dim()->set_dim_value(1 << 30);
        },
        "graph input 'x' has the shape [1x1073741824x1073741824], more than the 2^31 elements");
    add(
        "unnamed_weights", [](auto& m) { m.mutable_graph()->add_initializer()->set_data_type(1); },
        "weights without a name");
    add(
        "repeated_metadata",
        [](auto& m) {
            for (int i = 0; i < 2; ++i) {
                auto* e = m.add_metadata_props();
                e->set_key(graph::kMetaNetwork);
                e->set_value("eye");
            }
        },
        "the metadata key 'vkface.network' appears twice");
    return v;
}

INSTANTIATE_TEST_SUITE_P(Models, OnnxImportErrorsTest, ::testing::ValuesIn(badModels()),
                         [](const auto& p) { return p.param.name; });

TEST(OnnxImportErrors, BytesThatAreNoModel) {
    auto empty = importOnnx({});
    ASSERT_FALSE(empty);
    EXPECT_NE(empty.error().message.find("empty"), std::string::npos);
    const std::string text = "name,time,jawOpen\n0,0.0,0.5\n";
    auto csv = importOnnx(std::as_bytes(std::span(text)));
    ASSERT_FALSE(csv);
    EXPECT_TRUE(csv.error().message.find("not an ONNX model") != std::string::npos ||
                csv.error().message.find("has no graph") != std::string::npos)
        << csv.error().message;
}

TEST(OnnxImportErrors, UnsupportedOpsFailAtImportNamingTheNode) {
    onnx::ModelProto m = small();
    testing::nodeOf(m, "relu").set_name("");
    testing::nodeOf(m, "").set_op_type("LSTM");
    auto g = importOnnx(testing::toBytes(m));
    ASSERT_FALSE(g);
    EXPECT_NE(g.error().message.find("node 'LSTM_2': the op 'LSTM' is not supported"), std::string::npos)
        << g.error().message;
}

} // namespace
} // namespace vkface
