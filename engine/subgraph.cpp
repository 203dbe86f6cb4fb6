#include "engine/subgraph.hpp"

#include "engine/network_plan.hpp"

#include <fmt/format.h>
#include <set>

namespace vkface::graph {

Result<Graph> extractSubgraph(const Graph& original, const std::vector<std::string>& inputs,
                              const std::vector<std::string>& outputs, std::string name) {
    Graph g = original;
    VKFACE_TRY(g.validate());
    VKFACE_ASSIGN(plan::Plan shapes, plan::planNetwork(g, 1));
    Graph out;
    out.name = std::move(name);
    out.metadata = g.metadata;
    const std::set<std::string> cut(inputs.begin(), inputs.end());
    for (const std::string& in : inputs) {
        const int v = shapes.find(in);
        if (v < 0) {
            return makeError(fmt::format("'{}' is not a tensor of '{}'", in, g.name));
        }
        out.inputs.push_back({in, shapes.values[v].dims});
    }
    // Walk back from the outputs; a node is kept when something kept reads one of its outputs.
    std::set<std::string> needed(outputs.begin(), outputs.end());
    std::vector<const Node*> kept;
    for (auto it = g.nodes.rbegin(); it != g.nodes.rend(); ++it) {
        bool wanted = false;
        for (const std::string& o : it->outputs) {
            wanted = wanted || (needed.count(o) && !cut.count(o));
        }
        if (!wanted) {
            continue;
        }
        kept.push_back(&*it);
        for (const std::string& in : it->inputs) {
            if (in.empty() || cut.count(in)) {
                continue;
            }
            if (g.initializers.count(in)) {
                out.initializers[in] = g.initializers.at(in);
                continue;
            }
            for (const ValueInfo& gi : g.inputs) {
                if (gi.name == in) {
                    return makeError(fmt::format("computing {} needs '{}', an input of '{}' that is not among the "
                                                 "cut's inputs",
                                                 joinNames(outputs), in, g.name));
                }
            }
            needed.insert(in);
        }
    }
    for (auto it = kept.rbegin(); it != kept.rend(); ++it) {
        out.nodes.push_back(**it);
    }
    for (const std::string& o : outputs) {
        const int v = shapes.find(o);
        if (v < 0) {
            return makeError(fmt::format("'{}' is not a tensor of '{}'", o, g.name));
        }
        out.outputs.push_back({o, shapes.values[v].dims});
    }
    VKFACE_TRY(out.validate());
    return out;
}

} // namespace vkface::graph
