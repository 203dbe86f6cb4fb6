#include "engine/graph.hpp"

#include <cmath>
#include <fmt/format.h>
#include <set>

namespace vkface::graph {

namespace {

template <class T>
Result<T> typed(const Node& node, const std::string& attribute, T fallback, const char* typeName) {
    auto it = node.attributes.find(attribute);
    if (it == node.attributes.end()) {
        return fallback;
    }
    if (const T* v = std::get_if<T>(&it->second)) {
        return *v;
    }
    return makeError(
        fmt::format("node '{}' ({}): attribute '{}' should be {}", node.name, node.op, attribute, typeName));
}

} // namespace

Result<std::int64_t> Node::getInt(const std::string& attribute, std::int64_t fallback) const {
    return typed<std::int64_t>(*this, attribute, fallback, "an integer");
}
Result<float> Node::getFloat(const std::string& attribute, float fallback) const {
    return typed<float>(*this, attribute, fallback, "a float");
}
Result<std::string> Node::getString(const std::string& attribute, std::string fallback) const {
    return typed<std::string>(*this, attribute, std::move(fallback), "a string");
}
Result<std::vector<std::int64_t>> Node::getInts(const std::string& attribute,
                                                std::vector<std::int64_t> fallback) const {
    return typed<std::vector<std::int64_t>>(*this, attribute, std::move(fallback), "a list of integers");
}

std::uint64_t TensorData::elements() const {
    std::uint64_t n = 1;
    for (std::int64_t d : dims) {
        n *= static_cast<std::uint64_t>(std::max<std::int64_t>(d, 0));
    }
    return n;
}

Result<void> Graph::validate() {
    std::set<std::string> defined;
    for (const auto& [tensorName, data] : initializers) {
        for (std::int64_t d : data.dims) {
            if (d < 0) {
                return makeError(fmt::format("weights '{}' have a negative dimension", tensorName));
            }
        }
        const std::size_t held = data.isInteger ? data.ints.size() : data.values.size();
        if (held != data.elements()) {
            return makeError(fmt::format("weights '{}' hold {} values but their shape needs {} (a truncated or "
                                         "corrupt model?)",
                                         tensorName, held, data.elements()));
        }
        for (std::size_t i = 0; i < data.values.size(); ++i) {
            if (!std::isfinite(data.values[i])) {
                return makeError(fmt::format("weights '{}' contain a non-finite value ({}) at element {}; the model "
                                             "is damaged or was trained into divergence",
                                             tensorName, data.values[i], i));
            }
        }
        defined.insert(tensorName);
    }
    for (const ValueInfo& in : inputs) {
        if (in.dims.size() < 2) {
            return makeError(fmt::format("input '{}' needs a batch dimension and at least one more", in.name));
        }
        for (std::size_t i = 1; i < in.dims.size(); ++i) {
            if (in.dims[i] <= 0) {
                return makeError(fmt::format("input '{}' has dimension {} of size {}; every dimension but the batch "
                                             "must be fixed and positive",
                                             in.name, i, in.dims[i]));
            }
        }
        if (!defined.insert(in.name).second) {
            return makeError(fmt::format("the name '{}' is defined twice", in.name));
        }
    }

    // Kahn's algorithm; among the nodes ready at once, the earliest in the given order goes first, so an
    // already ordered graph keeps its order.
    std::vector<Node> pending = std::move(nodes);
    nodes.clear();
    std::map<std::string, std::vector<std::size_t>> waiting; // tensor -> nodes that read it
    std::vector<std::size_t> missing(pending.size(), 0);
    std::set<std::size_t> ready;
    for (std::size_t i = 0; i < pending.size(); ++i) {
        std::set<std::string> unique;
        for (const std::string& in : pending[i].inputs) {
            if (!in.empty() && !defined.count(in) && unique.insert(in).second) {
                waiting[in].push_back(i);
                ++missing[i];
            }
        }
        if (missing[i] == 0) {
            ready.insert(i);
        }
    }
    std::set<std::string> nodeNames;
    while (!ready.empty()) {
        const std::size_t i = *ready.begin();
        ready.erase(ready.begin());
        Node& n = pending[i];
        if (n.name.empty() || !nodeNames.insert(n.name).second) {
            return makeError(fmt::format("a node ({}) has an empty or repeated name '{}'", n.op, n.name));
        }
        if (n.outputs.empty()) {
            return makeError(fmt::format("node '{}' ({}) has no outputs", n.name, n.op));
        }
        for (const std::string& out : n.outputs) {
            if (out.empty() || !defined.insert(out).second) {
                return makeError(
                    fmt::format("node '{}' ({}) writes '{}', which is empty or already defined", n.name, n.op, out));
            }
            auto w = waiting.find(out);
            if (w != waiting.end()) {
                for (std::size_t j : w->second) {
                    if (--missing[j] == 0) {
                        ready.insert(j);
                    }
                }
                waiting.erase(w);
            }
        }
        nodes.push_back(std::move(n));
    }
    if (nodes.size() != pending.size()) {
        for (std::size_t i = 0; i < pending.size(); ++i) {
            if (missing[i] == 0) {
                continue;
            }
            for (const std::string& in : pending[i].inputs) {
                if (!in.empty() && !defined.count(in)) {
                    return makeError(fmt::format("node '{}' ({}) reads '{}', which nothing defines (or the graph "
                                                 "has a cycle)",
                                                 pending[i].name, pending[i].op, in));
                }
            }
        }
    }
    if (outputs.empty()) {
        return makeError(fmt::format("graph '{}' has no outputs", name));
    }
    for (const ValueInfo& out : outputs) {
        if (!defined.count(out.name) || initializers.count(out.name)) {
            return makeError(fmt::format("graph output '{}' is not computed by any node", out.name));
        }
    }
    return {};
}

std::uint64_t Graph::parameterCount() const {
    std::uint64_t n = 0;
    for (const auto& [tensorName, data] : initializers) {
        n += data.values.size();
    }
    return n;
}

const Node* Graph::producer(const std::string& tensor) const {
    for (const Node& n : nodes) {
        for (const std::string& out : n.outputs) {
            if (out == tensor) {
                return &n;
            }
        }
    }
    return nullptr;
}

std::vector<const Node*> Graph::consumers(const std::string& tensor) const {
    std::vector<const Node*> out;
    for (const Node& n : nodes) {
        for (const std::string& in : n.inputs) {
            if (in == tensor) {
                out.push_back(&n);
                break;
            }
        }
    }
    return out;
}

std::vector<std::string> splitNames(const std::string& s) {
    std::vector<std::string> out;
    std::size_t start = 0;
    while (start <= s.size() && !s.empty()) {
        const std::size_t comma = s.find(',', start);
        out.push_back(s.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
        if (comma == std::string::npos) {
            break;
        }
        start = comma + 1;
    }
    return out;
}

std::string joinNames(const std::vector<std::string>& names) {
    std::string out;
    for (std::size_t i = 0; i < names.size(); ++i) {
        out += (i ? "," : "") + names[i];
    }
    return out;
}

} // namespace vkface::graph
