#include "tests/support/opencv_reference.hpp"

#include "engine/network.hpp"
#include "engine/onnx.hpp"
#include "tests/support/graph_reference.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

namespace vkface::testing {

Result<std::map<std::string, HostTensor>> runOpenCvOnnx(std::span<const std::byte> model,
                                                        const std::map<std::string, HostTensor>& inputs,
                                                        const std::vector<std::string>& outputs) {
    VKFACE_ASSIGN(tools::OpenCvNetwork net, tools::OpenCvNetwork::fromOnnx(model));
    return net.run(inputs, outputs);
}

Result<std::vector<OpenCvComparison>> compareWithOpenCv(DeviceContext& device, const graph::Graph& g,
                                                        std::uint32_t batch, std::uint32_t seed, Precision precision) {
    VKFACE_ASSIGN(std::vector<std::byte> model, exportOnnx(g));
    NetworkOptions options;
    options.batch = batch;
    options.precision = precision;
    VKFACE_ASSIGN(std::unique_ptr<Network> net, Network::create(device, g, options));

    std::map<std::string, HostTensor> inputs;
    std::map<std::string, std::vector<float>> values;
    for (std::size_t i = 0; i < net->inputCount(); ++i) {
        const std::string& name = net->inputName(i);
        HostTensor t;
        t.dims = net->graph().inputs[i].dims;
        t.dims[0] = batch;
        t.values = randomUniform(net->input(i).shape.elements(), -1.0f, 1.0f, seed + static_cast<std::uint32_t>(i));
        VKFACE_TRY(net->setInput(name, t.values));
        values[name] = t.values;
        inputs[name] = std::move(t);
    }
    std::vector<std::string> outputNames;
    for (std::size_t i = 0; i < net->outputCount(); ++i) {
        outputNames.push_back(net->outputName(i));
        VKFACE_TRY(const_cast<Tensor&>(net->output(i)).poison());
    }
    VKFACE_TRY(net->run());
    VKFACE_ASSIGN(auto opencv, runOpenCvOnnx(model, inputs, outputNames));
    const auto reference = runGraphReference(net->graph(), batch, values);

    std::vector<OpenCvComparison> out;
    for (const std::string& name : outputNames) {
        OpenCvComparison c;
        c.output = name;
        VKFACE_ASSIGN(c.engine, net->readOutput(name));
        const Reference& r = reference.at(name);
        c.opencv.value.assign(opencv.at(name).values.begin(), opencv.at(name).values.end());
        c.opencv.magnitude = r.magnitude;
        c.comparison = compare(c.engine, c.opencv);
        out.push_back(std::move(c));
    }
    return out;
}

void expectMatchesOpenCv(DeviceContext& device, const graph::Graph& g, std::uint32_t batch, double tolerance,
                         std::uint32_t seed, Precision precision) {
    auto compared = compareWithOpenCv(device, g, batch, seed, precision);
    ASSERT_TRUE(compared) << compared.error().message;
    for (const OpenCvComparison& c : *compared) {
        EXPECT_TRUE(c.comparison.passed(tolerance)) << "output '" << c.output << "', batch " << batch << ", tolerance "
                                                    << tolerance << ": " << c.comparison.describe(c.engine, c.opencv);
    }
}

} // namespace vkface::testing
