// Terse construction of engine graphs in tests.
#pragma once

#include "engine/graph.hpp"
#include "tests/support/reference.hpp"

namespace vkface::testing {

class GraphBuilder {
public:
    explicit GraphBuilder(std::uint32_t seed = 1)
        : seed_(seed) {}

    GraphBuilder& input(const std::string& name, std::vector<std::int64_t> dims);
    GraphBuilder& output(const std::string& name);
    // Random weights in [-scale, scale).
    std::string weights(const std::string& name, std::vector<std::int64_t> dims, float scale);
    std::string ints(const std::string& name, std::vector<std::int64_t> values);
    GraphBuilder& node(const std::string& op, const std::string& name, std::vector<std::string> inputs,
                       std::vector<std::string> outputs, std::map<std::string, graph::Attribute> attributes = {});
    graph::Graph build() { return graph_; }
    graph::Graph& graph() { return graph_; }

private:
    graph::Graph graph_;
    std::uint32_t seed_;
};

} // namespace vkface::testing
