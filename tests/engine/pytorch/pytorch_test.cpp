// PyTorch as a second, independent reference: export_face_net.py (run first, as a ctest fixture) exports a
// network of the paper's shape with torch.onnx.export and saves inputs and PyTorch's outputs in the folder
// VKFACE_PYTORCH_EXPORT (in the build folder). The model must import as it is and give the same outputs on
// the engine.
#include "engine/network.hpp"
#include "engine/onnx.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/graph_reference.hpp"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

namespace vkface {
namespace {

std::vector<float> readFloats(const std::filesystem::path& path) {
    std::ifstream f(path, std::ios::binary);
    std::vector<char> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    std::vector<float> out(bytes.size() / sizeof(float));
    if (!out.empty()) {
        std::memcpy(out.data(), bytes.data(), out.size() * sizeof(float));
    }
    return out;
}

class PyTorchExport : public testing::DeviceTest {};

TEST_F(PyTorchExport, RunsOnTheEngineAsInPyTorch) {
    const std::filesystem::path dir = VKFACE_PYTORCH_EXPORT;
    ASSERT_TRUE(std::filesystem::exists(dir / "model.onnx"))
        << "no model in " << dir << ": run this test through ctest, whose fixture engine.PyTorchExport writes it "
        << "(or run tests/engine/pytorch/export_face_net.py " << dir << ")";
    auto imported = loadOnnx(dir / "model.onnx");
    ASSERT_TRUE(imported) << imported.error().message;
    graph::Graph g = std::move(imported).value();
    ASSERT_TRUE(g.validate()) << g.validate().error().message;
    ASSERT_EQ(g.inputs.size(), 4u);
    ASSERT_EQ(g.outputs.size(), 1u);

    std::map<std::string, std::vector<float>> inputs;
    std::uint32_t batch = 0;
    for (const graph::ValueInfo& in : g.inputs) {
        inputs[in.name] = readFloats(dir / (in.name + ".f32"));
        std::uint64_t perItem = 1;
        for (std::size_t i = 1; i < in.dims.size(); ++i) {
            perItem *= static_cast<std::uint64_t>(in.dims[i]);
        }
        ASSERT_EQ(inputs[in.name].size() % perItem, 0u) << in.name;
        batch = static_cast<std::uint32_t>(inputs[in.name].size() / perItem);
    }
    ASSERT_GE(batch, 2u) << "the export holds more than one batch item";

    NetworkOptions options;
    options.batch = batch;
    auto net = Network::create(device(), g, options);
    ASSERT_TRUE(net) << net.error().message;
    for (const auto& [name, values] : inputs) {
        ASSERT_TRUE((*net)->setInput(name, values));
    }
    ASSERT_TRUE(const_cast<Tensor&>((*net)->output(0)).poison());
    ASSERT_TRUE((*net)->run());
    auto got = (*net)->readOutput(g.outputs[0].name);
    ASSERT_TRUE(got);

    // PyTorch's values, measured against the magnitudes of the double-precision interpreter.
    testing::Reference expected = testing::runGraphReference(g, batch, inputs).at(g.outputs[0].name);
    const std::vector<float> torch = readFloats(dir / (g.outputs[0].name + ".f32"));
    ASSERT_EQ(torch.size(), expected.value.size());
    expected.value.assign(torch.begin(), torch.end());
    EXPECT_MATCHES_REFERENCE(*got, expected, 1e-4);
}

} // namespace
} // namespace vkface
