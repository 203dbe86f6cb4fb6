#include "tests/support/graph_builder.hpp"

namespace vkface::testing {

GraphBuilder& GraphBuilder::input(const std::string& name, std::vector<std::int64_t> dims) {
    graph_.inputs.push_back({name, std::move(dims)});
    return *this;
}

GraphBuilder& GraphBuilder::output(const std::string& name) {
    graph_.outputs.push_back({name, {}});
    return *this;
}

std::string GraphBuilder::weights(const std::string& name, std::vector<std::int64_t> dims, float scale) {
    graph::TensorData t;
    t.dims = std::move(dims);
    t.values = randomUniform(t.elements(), -scale, scale, seed_++);
    graph_.initializers[name] = std::move(t);
    return name;
}

std::string GraphBuilder::ints(const std::string& name, std::vector<std::int64_t> values) {
    graph::TensorData t;
    t.dims = {static_cast<std::int64_t>(values.size())};
    t.ints = std::move(values);
    t.isInteger = true;
    graph_.initializers[name] = std::move(t);
    return name;
}

GraphBuilder& GraphBuilder::node(const std::string& op, const std::string& name, std::vector<std::string> inputs,
                                 std::vector<std::string> outputs, std::map<std::string, graph::Attribute> attributes) {
    graph_.nodes.push_back({name, op, std::move(inputs), std::move(outputs), std::move(attributes)});
    return *this;
}

} // namespace vkface::testing
