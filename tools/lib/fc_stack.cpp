#include "tools/lib/fc_stack.hpp"

#include <cmath>
#include <fmt/format.h>
#include <random>

namespace vkface::tools {

Result<graph::Graph> fullyConnectedStack(const std::vector<std::uint32_t>& sizes, std::uint32_t seed) {
    if (sizes.size() < 2) {
        return makeError("a fully connected stack needs the input features and at least one layer's outputs (sizes "
                         "such as 1536,1000)");
    }
    for (std::size_t i = 0; i < sizes.size(); ++i) {
        if (sizes[i] == 0) {
            return makeError(fmt::format("a fully connected stack's sizes must be positive (size {} is 0)", i));
        }
    }
    // An ONNX file is one protobuf message, which may not exceed 2 GiB: about 500 M fp32 parameters.
    constexpr std::uint64_t kMaxParameters = 400'000'000;
    std::uint64_t parameters = 0;
    for (std::size_t i = 1; i < sizes.size(); ++i) {
        parameters += std::uint64_t(sizes[i - 1]) * sizes[i] + sizes[i];
    }
    if (parameters > kMaxParameters) {
        return makeError(fmt::format("a fully connected stack of these sizes has {:.0f} M parameters; an ONNX model "
                                     "file (at most 2 GiB) holds at most {} M",
                                     parameters / 1e6, kMaxParameters / 1'000'000));
    }
    graph::Graph g;
    g.name = "fully connected stack";
    g.inputs.push_back({"input", {1, sizes[0]}});
    std::mt19937 rng(seed);
    std::string x = "input";
    for (std::size_t i = 1; i < sizes.size(); ++i) {
        const std::string name = fmt::format("fc{}", i);
        const std::int64_t in = sizes[i - 1], out = sizes[i];
        std::uniform_real_distribution<float> u(-1.0f / std::sqrt(float(in)), 1.0f / std::sqrt(float(in)));
        graph::TensorData w{{out, in}, std::vector<float>(std::size_t(out * in)), {}};
        graph::TensorData b{{out}, std::vector<float>(std::size_t(out)), {}};
        for (float& v : w.values) {
            v = u(rng);
        }
        for (float& v : b.values) {
            v = u(rng);
        }
        g.initializers[name + ".weight"] = std::move(w);
        g.initializers[name + ".bias"] = std::move(b);
        const std::string y = i + 1 < sizes.size() ? name + ".linear" : "output";
        g.nodes.push_back({name, "Gemm", {x, name + ".weight", name + ".bias"}, {y}, {{"transB", std::int64_t(1)}}});
        x = y;
        if (i + 1 < sizes.size()) {
            g.nodes.push_back({name + ".relu", "Relu", {y}, {name + ".out"}, {}});
            x = name + ".out";
        }
    }
    g.outputs.push_back({"output", {1, sizes.back()}});
    VKFACE_TRY(g.validate());
    return g;
}

} // namespace vkface::tools
