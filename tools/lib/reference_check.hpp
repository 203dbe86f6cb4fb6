// Checking a network's outputs: the error measure, and the double-precision CPU interpreter of engine graphs
// (tests/support/graph_reference) as the reference where OpenCV DNN is not in the build (the GPU bundle).
#pragma once

#include "core/result.hpp"
#include "engine/graph.hpp"
#include "tools/lib/opencv_dnn.hpp"

#include <map>
#include <span>
#include <string>
#include <vector>

namespace vkface::tools {

// max |a - b| over max |b|: the error relative to the scale of the reference output.
double scaledError(std::span<const float> a, std::span<const float> b);

// Runs `g` on `inputs` (batch 1) in double precision on the CPU and returns `outputs` by name, as float.
Result<std::map<std::string, HostTensor>> runCpuReference(const graph::Graph& g,
                                                          const std::map<std::string, HostTensor>& inputs,
                                                          const std::vector<std::string>& outputs);

} // namespace vkface::tools
