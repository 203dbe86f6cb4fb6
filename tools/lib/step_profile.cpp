#include "tools/lib/step_profile.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <map>

namespace vkface::tools {

std::string stepProfileTable(const Profiler& profiler, std::uint32_t slot) {
    struct Row {
        double ms = 0, flops = 0;
        int dispatches = 0;
    };
    std::map<std::string, Row> rows;
    double total = 0;
    for (const KernelStats& k : profiler.stats(slot)) {
        Row& row = rows[k.info.label + " [" + k.info.kernel + "]"];
        row.ms += k.medianNs / 1e6;
        row.flops += static_cast<double>(k.info.flops);
        ++row.dispatches;
        total += k.medianNs / 1e6;
    }
    std::vector<std::pair<std::string, Row>> sorted(rows.begin(), rows.end());
    std::sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) { return a.second.ms > b.second.ms; });
    std::string table = fmt::format("profiled step: {:.1f} ms in all\n", total);
    for (const auto& [name, row] : sorted) {
        table += fmt::format("  {:>9.2f} ms {:>5.1f}%  {:>6.1f} GFLOP/s  {:>3} x  {}\n", row.ms, 100 * row.ms / total,
                             row.ms > 0 ? row.flops / row.ms / 1e6 : 0.0, row.dispatches, name);
    }
    return table;
}

} // namespace vkface::tools
