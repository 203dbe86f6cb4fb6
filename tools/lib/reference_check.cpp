#include "tools/lib/reference_check.hpp"

#include "tests/support/graph_reference.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

namespace vkface::tools {

double scaledError(std::span<const float> a, std::span<const float> b) {
    if (a.size() != b.size()) {
        return INFINITY;
    }
    double scale = 0, worst = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        scale = std::max(scale, double(std::abs(b[i])));
        const double d = std::abs(double(a[i]) - double(b[i]));
        worst = std::isnan(d) ? INFINITY : std::max(worst, d);
    }
    return worst / std::max(scale, 1e-12);
}

Result<std::map<std::string, HostTensor>> runCpuReference(const graph::Graph& g,
                                                          const std::map<std::string, HostTensor>& inputs,
                                                          const std::vector<std::string>& outputs) {
    std::map<std::string, std::vector<float>> values;
    for (const graph::ValueInfo& in : g.inputs) {
        const auto it = inputs.find(in.name);
        if (it == inputs.end()) {
            return makeError(fmt::format("the CPU reference needs the network's input '{}'", in.name));
        }
        values[in.name] = it->second.values;
    }
    const std::map<std::string, testing::Reference> results = testing::runGraphReference(g, 1, values);
    std::map<std::string, HostTensor> out;
    for (const std::string& name : outputs) {
        const auto it = results.find(name);
        if (it == results.end()) {
            return makeError(fmt::format("the CPU reference has no output '{}'", name));
        }
        HostTensor t;
        t.values.assign(it->second.value.begin(), it->second.value.end());
        out[name] = std::move(t);
    }
    return out;
}

} // namespace vkface::tools
