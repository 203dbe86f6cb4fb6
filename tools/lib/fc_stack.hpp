// A stack of fully connected layers of given sizes, with random weights: the model `vkface model fc` writes, to
// time (and tune) a layer shape that no face network has with `vkface bench --model`.
#pragma once

#include "engine/graph.hpp"

#include <cstdint>
#include <vector>

namespace vkface::tools {

// Input "input" [N, sizes[0]], then one Gemm (transB, as PyTorch exports Linear) per following size, named
// fc1, fc2, ..., with a ReLU after each but the last, whose result is "output". Weights and biases uniform in
// +-1/sqrt(fan-in) from `seed`. Fewer than two sizes, or a zero size, is an error.
Result<graph::Graph> fullyConnectedStack(const std::vector<std::uint32_t>& sizes, std::uint32_t seed);

} // namespace vkface::tools
