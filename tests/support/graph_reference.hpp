// A double-precision interpreter of engine graphs (the ops the engine supports, with ONNX semantics), for
// checking compiled networks on graphs of any shape. Slow and simple on purpose.
#pragma once

#include "engine/graph.hpp"
#include "tests/support/reference.hpp"

#include <map>
#include <string>
#include <vector>

namespace vkface::testing {

// Inputs by name (batch-first, float); returns every graph output by name. Aborts on unsupported ops: it is
// only run on graphs the test built.
std::map<std::string, Reference> runGraphReference(const graph::Graph& g, std::uint32_t batch,
                                                   const std::map<std::string, std::vector<float>>& inputs);

} // namespace vkface::testing
