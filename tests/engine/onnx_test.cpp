#include "engine/network_plan.hpp"
#include "engine/onnx.hpp"
#include "tests/engine/onnx_fixtures.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/graph_builder.hpp"
#include "tests/support/opencv_reference.hpp"

#include <onnx/checker.h>

#include <cstring>
#include <limits>

namespace vkface {
namespace {

using testing::GraphBuilder;
using Ints = std::vector<std::int64_t>;

// Every op and attribute type the importer carries, weights with awkward bit patterns, and metadata.
graph::Graph everyOp() {
    GraphBuilder b(11);
    b.graph().name = "every_op";
    b.input("image", {1, 3, 9, 11}).input("scale", {1, 1});
    const std::string w = b.weights("conv.w", {4, 3, 3, 3}, 0.5f);
    std::vector<float>& v = b.graph().initializers[w].values;
    v[0] = -0.0f;
    v[1] = std::numeric_limits<float>::denorm_min();
    v[2] = std::numeric_limits<float>::max();
    v[3] = std::numeric_limits<float>::lowest();
    v[4] = 1e-38f;
    b.node("Conv", "conv", {"image", w, b.weights("conv.b", {4}, 0.1f)}, {"c"},
           {{"kernel_shape", Ints{3, 3}},
            {"pads", Ints{1, 1, 1, 1}},
            {"strides", Ints{1, 1}},
            {"auto_pad", std::string("NOTSET")}});
    b.node("Relu", "relu", {"c"}, {"r"});
    b.node("MaxPool", "pool", {"r"}, {"p"},
           {{"kernel_shape", Ints{2, 2}}, {"strides", Ints{2, 2}}, {"ceil_mode", std::int64_t(1)}});
    b.node("Reshape", "reshape", {"p", b.ints("shape", {0, -1})}, {"flat"});
    b.node("MatMul", "matmul", {"flat", b.weights("mm.w", {4 * 5 * 6, 7}, 0.2f)}, {"mm"});
    b.node("Add", "bias", {"mm", b.weights("mm.b", {7}, 0.2f)}, {"lin"});
    b.node("Sigmoid", "sigmoid", {"lin"}, {"s"});
    b.node("Mul", "gate", {"s", "scale"}, {"g"});
    b.node("Dropout", "dropout", {"g"}, {"d"});
    b.node("Gemm", "fc", {"d", b.weights("fc.w", {5, 7}, 0.3f), b.weights("fc.b", {5}, 0.1f)}, {"fc"},
           {{"alpha", 0.5f}, {"beta", 2.0f}, {"transB", std::int64_t(1)}});
    b.node("Flatten", "flatten", {"fc"}, {"f"}, {{"axis", std::int64_t(1)}});
    b.node("Concat", "concat", {"f", "d"}, {"cat"}, {{"axis", std::int64_t(1)}});
    b.node("Identity", "identity", {"cat"}, {"weights"});
    b.output("weights").output("s");
    b.graph().outputs[0].dims = {1, 12};
    b.graph().metadata[graph::kMetaOutputNames] = "jawOpen,mouthClose,mouthFunnel,tongueOut";
    b.graph().metadata[graph::kMetaNetwork] = "expression";
    b.graph().metadata[graph::kMetaConfig] = R"({"channels": 4, "hidden": [7, 5]})";
    return b.build();
}

void expectSameGraph(const graph::Graph& a, const graph::Graph& b) {
    EXPECT_EQ(a.name, b.name);
    ASSERT_EQ(a.inputs.size(), b.inputs.size());
    for (std::size_t i = 0; i < a.inputs.size(); ++i) {
        EXPECT_EQ(a.inputs[i].name, b.inputs[i].name);
        EXPECT_EQ(a.inputs[i].dims, b.inputs[i].dims) << a.inputs[i].name;
    }
    ASSERT_EQ(a.outputs.size(), b.outputs.size());
    for (std::size_t i = 0; i < a.outputs.size(); ++i) {
        EXPECT_EQ(a.outputs[i].name, b.outputs[i].name);
        EXPECT_EQ(a.outputs[i].dims, b.outputs[i].dims) << a.outputs[i].name;
    }
    ASSERT_EQ(a.nodes.size(), b.nodes.size());
    for (std::size_t i = 0; i < a.nodes.size(); ++i) {
        SCOPED_TRACE(a.nodes[i].name);
        EXPECT_EQ(a.nodes[i].name, b.nodes[i].name);
        EXPECT_EQ(a.nodes[i].op, b.nodes[i].op);
        EXPECT_EQ(a.nodes[i].inputs, b.nodes[i].inputs);
        EXPECT_EQ(a.nodes[i].outputs, b.nodes[i].outputs);
        EXPECT_TRUE(a.nodes[i].attributes == b.nodes[i].attributes);
    }
    ASSERT_EQ(a.initializers.size(), b.initializers.size());
    for (const auto& [name, t] : a.initializers) {
        SCOPED_TRACE(name);
        ASSERT_TRUE(b.initializers.count(name));
        const graph::TensorData& u = b.initializers.at(name);
        EXPECT_EQ(t.dims, u.dims);
        EXPECT_EQ(t.isInteger, u.isInteger);
        EXPECT_EQ(t.ints, u.ints);
        ASSERT_EQ(t.values.size(), u.values.size());
        EXPECT_TRUE(t.values.empty() ||
                    std::memcmp(t.values.data(), u.values.data(), t.values.size() * sizeof(float)) == 0)
            << "weights must come back bit for bit";
    }
    EXPECT_EQ(a.metadata, b.metadata);
}

TEST(Onnx, ExportThenImportGivesTheSameGraph) {
    graph::Graph g = everyOp();
    g.nodes[0].attributes["vkface.gains"] = std::vector<float>{0.25f, -1.5f, 3e-20f}; // FLOATS travel too
    auto bytes = exportOnnx(g);
    ASSERT_TRUE(bytes) << bytes.error().message;
    auto back = importOnnx(*bytes);
    ASSERT_TRUE(back) << back.error().message;
    g.outputs[1].dims = {1, 7}; // inferred at export
    expectSameGraph(g, *back);
    auto again = exportOnnx(*back);
    ASSERT_TRUE(again);
    EXPECT_EQ(*again, *bytes) << "export is deterministic";
    ASSERT_TRUE(back->validate()) << back->validate().error().message;
}

TEST(Onnx, ExportIsAValidOnnxModelAndSaysWhoWroteIt) {
    const onnx::ModelProto m = testing::toProto(everyOp());
    try {
        onnx::checker::check_model(m);
    } catch (const std::exception& e) {
        FAIL() << "the ONNX checker rejects the export: " << e.what();
    }
    EXPECT_EQ(m.producer_name(), "vkface");
    EXPECT_EQ(m.ir_version(), kOnnxExportIrVersion);
    ASSERT_EQ(m.opset_import_size(), 1);
    EXPECT_EQ(m.opset_import(0).domain(), "");
    EXPECT_EQ(m.opset_import(0).version(), 13);
    ASSERT_EQ(m.graph().input(0).type().tensor_type().shape().dim_size(), 4);
    EXPECT_EQ(m.graph().input(0).type().tensor_type().shape().dim(0).dim_param(), "batch");
    EXPECT_EQ(m.graph().input(0).type().tensor_type().shape().dim(3).dim_value(), 11);
    EXPECT_TRUE(m.graph().initializer(0).has_raw_data());
    EXPECT_EQ(m.metadata_props_size(), 4); // vkface's three and blendshape_names (onnx.hpp)
}

TEST(Onnx, ExportRejectsWeightsThatDoNotFitTheirShape) {
    graph::Graph g = everyOp();
    g.initializers["fc.w"].values.pop_back();
    auto bytes = exportOnnx(g);
    ASSERT_FALSE(bytes);
    EXPECT_NE(bytes.error().message.find("weights 'fc.w' hold 34 values but their shape needs 35"), std::string::npos)
        << bytes.error().message;
}

TEST(OnnxFile, SaveThenLoad) {
    testing::TempDir dir;
    const auto path = dir.path() / "every_op.onnx";
    ASSERT_TRUE(saveOnnx(everyOp(), path));
    auto loaded = loadOnnx(path);
    ASSERT_TRUE(loaded) << loaded.error().message;
    graph::Graph expected = everyOp();
    expected.outputs[1].dims = {1, 7};
    expectSameGraph(expected, *loaded);
    EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), {}), 1) << "no temporary file left";
}

TEST(OnnxFile, LoadErrorsNameThePath) {
    testing::TempDir dir;
    auto missing = loadOnnx(dir.path() / "absent.onnx");
    ASSERT_FALSE(missing);
    EXPECT_NE(missing.error().message.find("absent.onnx: the file does not exist"), std::string::npos)
        << missing.error().message;
    auto directory = loadOnnx(dir.path());
    ASSERT_FALSE(directory);
    EXPECT_NE(directory.error().message.find("is a directory"), std::string::npos);

    auto bytes = exportOnnx(everyOp());
    ASSERT_TRUE(bytes);
    const auto cut = dir.path() / "cut.onnx";
    std::ofstream(cut, std::ios::binary).write(reinterpret_cast<const char*>(bytes->data()), 1000);
    auto truncated = loadOnnx(cut);
    ASSERT_FALSE(truncated);
    EXPECT_NE(truncated.error().message.find("loading " + cut.string() + ": "), std::string::npos)
        << truncated.error().message;
}

TEST(OnnxFile, SaveIntoAMissingFolderIsAClearError) {
    testing::TempDir dir;
    auto saved = saveOnnx(everyOp(), dir.path() / "no" / "such" / "model.onnx");
    ASSERT_FALSE(saved);
    EXPECT_NE(saved.error().message.find("cannot create"), std::string::npos) << saved.error().message;
    EXPECT_NE(saved.error().message.find("No such file or directory"), std::string::npos) << saved.error().message;
}

// A write that fails halfway (here: the file size limit, as a full disk would) reports the error and leaves the
// model that was there before untouched, with no partial file beside it.
TEST(OnnxFile, AFailedWriteLeavesThePreviousModelIntact) {
    testing::TempDir dir;
    const auto path = dir.path() / "model.onnx";
    GraphBuilder small;
    small.input("x", {1, 4}).node("Relu", "relu", {"x"}, {"y"}).output("y");
    ASSERT_TRUE(saveOnnx(small.build(), path));
    const std::vector<std::byte> before = testing::readBytes(path);

    Result<void> saved;
    testing::withFileSizeLimit(4096, [&] { saved = saveOnnx(everyOp(), path); }); // about 10 KB

    ASSERT_FALSE(saved);
    EXPECT_NE(saved.error().message.find("saving " + path.string() + ": writing"), std::string::npos)
        << saved.error().message;
    EXPECT_NE(saved.error().message.find("File too large"), std::string::npos) << saved.error().message;
    EXPECT_EQ(testing::readBytes(path), before);
    EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), {}), 1) << "no temporary file left";
}

// 4 x 7 x 0x6db6db6db6db6db7 wraps to 4 in 64 bits: without care such a target shape passes for a view of
// 4 values.
TEST(Onnx, AReshapeWhoseSizesWrapAroundFailsToPlan) {
    GraphBuilder b;
    b.input("x", {1, 4});
    b.node("Reshape", "reshape", {"x", b.ints("shape", {1, 4, 7, 0x6db6db6db6db6db7})}, {"y"});
    auto g = importOnnx(exportOnnx(b.output("y").build()).value());
    ASSERT_TRUE(g) << g.error().message;
    ASSERT_TRUE(g->validate());
    auto plan = plan::planNetwork(*g, 1);
    ASSERT_FALSE(plan) << "planned a reshape of 4 values to far more";
    EXPECT_NE(plan.error().message.find("node 'reshape' (Reshape): cannot reshape [1x4]"), std::string::npos)
        << plan.error().message;
}

// The fuzzer's findings and seeds (tests/fuzz): each must give a clean result, whatever it is.
TEST(OnnxCorpus, EveryFileImportsOrFailsCleanly) {
    const std::filesystem::path corpus = "tests/engine/onnx_corpus";
    ASSERT_TRUE(std::filesystem::is_directory(corpus)) << "run from the source folder (ctest does)";
    int files = 0, imported = 0, planned = 0;
    for (const auto& entry : std::filesystem::directory_iterator(corpus)) {
        if (!entry.is_regular_file() || entry.path().filename() == "README.md") {
            continue;
        }
        SCOPED_TRACE(entry.path().string());
        ++files;
        auto g = loadOnnx(entry.path());
        if (!g) {
            EXPECT_FALSE(g.error().message.empty());
            continue;
        }
        ++imported;
        auto bytes = exportOnnx(*g);
        ASSERT_TRUE(bytes) << bytes.error().message;
        auto again = importOnnx(*bytes);
        ASSERT_TRUE(again) << again.error().message;
        auto twice = exportOnnx(*again);
        ASSERT_TRUE(twice) << twice.error().message;
        EXPECT_EQ(*twice, *bytes) << "export, import, export gives the same bytes";
        if (Result<void> valid = g->validate(); !valid) {
            EXPECT_FALSE(valid.error().message.empty());
            continue;
        }
        for (std::uint32_t batch : {1u, 3u}) {
            auto plan = plan::planNetwork(*g, batch);
            planned += plan.ok();
            EXPECT_TRUE(plan.ok() || !plan.error().message.empty());
        }
    }
    EXPECT_GE(files, 10);
    EXPECT_GE(imported, 3) << "the seeds are valid models";
    EXPECT_GE(planned, 2);
}

// Towers of the paper's shape (per frame and scale: conv, ReLU, max pool, conv, ReLU), flattened, concatenated,
// Gemm + ReLU, Gemm + ReLU, Gemm; two frames at 65x58 and 33x29 as in the paper, few channels.
graph::Graph paperShaped(std::int64_t channels, std::int64_t hidden, std::int64_t outputs) {
    GraphBuilder b(3);
    b.graph().name = "towers";
    std::vector<std::string> features;
    std::int64_t k = 0;
    for (const std::string frame : {"now", "past"}) {
        for (const auto& [scale, h, w] : {std::tuple{"large", 58, 65}, std::tuple{"small", 29, 33}}) {
            const std::string t = frame + "_" + scale;
            b.input(t, {1, 3, h, w});
            b.node("Conv", t + ".conv1",
                   {t, b.weights(t + ".w1", {channels, 3, 6, 6}, 0.2f), b.weights(t + ".b1", {channels}, 0.1f)},
                   {t + ".c1"}, {{"kernel_shape", Ints{6, 6}}, {"strides", Ints{1, 1}}});
            b.node("Relu", t + ".relu1", {t + ".c1"}, {t + ".r1"});
            b.node("MaxPool", t + ".pool", {t + ".r1"}, {t + ".p"},
                   {{"kernel_shape", Ints{2, 2}}, {"strides", Ints{2, 2}}});
            b.node("Conv", t + ".conv2",
                   {t + ".p", b.weights(t + ".w2", {channels, channels, 6, 6}, 0.1f),
                    b.weights(t + ".b2", {channels}, 0.1f)},
                   {t + ".c2"}, {{"kernel_shape", Ints{6, 6}}});
            b.node("Relu", t + ".relu2", {t + ".c2"}, {t + ".r2"});
            b.node("Flatten", t + ".flatten", {t + ".r2"}, {t + ".f"}, {{"axis", std::int64_t(1)}});
            features.push_back(t + ".f");
            k += channels * ((h - 5) / 2 - 5) * ((w - 5) / 2 - 5);
        }
    }
    b.node("Concat", "concat", features, {"features"}, {{"axis", std::int64_t(1)}});
    b.node("Gemm", "fc1", {"features", b.weights("fc1.w", {hidden, k}, 0.03f), b.weights("fc1.b", {hidden}, 0.1f)},
           {"h1"}, {{"transB", std::int64_t(1)}});
    b.node("Relu", "fc1.relu", {"h1"}, {"h1r"});
    b.node("Gemm", "fc2", {"h1r", b.weights("fc2.w", {hidden, hidden}, 0.2f), b.weights("fc2.b", {hidden}, 0.1f)},
           {"h2"});
    b.node("Relu", "fc2.relu", {"h2"}, {"h2r"});
    b.node("Gemm", "fc3", {"h2r", b.weights("fc3.w", {outputs, hidden}, 0.2f), b.weights("fc3.b", {outputs}, 0.1f)},
           {"weights"}, {{"transB", std::int64_t(1)}});
    b.output("weights");
    return b.build();
}

class OnnxOpenCv : public testing::DeviceTest {};

TEST_F(OnnxOpenCv, PaperShapedTowersMatchOpenCv) {
    const graph::Graph g = paperShaped(/* channels= */ 3, /* hidden= */ 24, /* outputs= */ 7);
    testing::expectMatchesOpenCv(device(), g, /* batch= */ 1, 1e-4);
    testing::expectMatchesOpenCv(device(), g, /* batch= */ 2, 1e-4, /* seed= */ 9);
}

TEST_F(OnnxOpenCv, ReshapeMatMulAddSigmoidMatchOpenCv) {
    GraphBuilder b(5);
    b.input("x", {1, 2, 5, 3});
    b.node("Reshape", "reshape", {"x", b.ints("shape", {0, -1})}, {"flat"});
    b.node("MatMul", "matmul", {"flat", b.weights("m", {30, 13}, 0.3f)}, {"mm"});
    b.node("Add", "bias", {"mm", b.weights("bias", {13}, 0.2f)}, {"lin"});
    b.node("Sigmoid", "sigmoid", {"lin"}, {"y"});
    b.output("y");
    testing::expectMatchesOpenCv(device(), b.build(), /* batch= */ 3, 1e-4);
}

} // namespace
} // namespace vkface
