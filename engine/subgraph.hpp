// Cutting a graph: the part that computes `outputs` from `inputs`, where the inputs may be any tensors of
// the original (the cut points become the new graph's inputs, with their inferred shapes). Weights are copied
// only where used. A network split this way computes exactly what the whole one does.
#pragma once

#include "engine/graph.hpp"

#include <string>
#include <vector>

namespace vkface::graph {

Result<Graph> extractSubgraph(const Graph& g, const std::vector<std::string>& inputs,
                              const std::vector<std::string>& outputs, std::string name);

} // namespace vkface::graph
