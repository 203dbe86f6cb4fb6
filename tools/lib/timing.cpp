#include "tools/lib/timing.hpp"

#include "engine/profiler.hpp"

#include <algorithm>

namespace vkface::tools {

Result<Timing> timeRuns(std::size_t warmup, std::size_t runs, const std::function<Result<void>()>& body) {
    for (std::size_t i = 0; i < warmup; ++i) {
        VKFACE_TRY(body());
    }
    std::vector<double> ms;
    for (std::size_t i = 0; i < runs; ++i) {
        const auto start = std::chrono::steady_clock::now();
        VKFACE_TRY(body());
        ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    }
    Timing t;
    t.runs = ms.size();
    if (!ms.empty()) {
        t.medianMs = median(ms);
        t.minMs = *std::min_element(ms.begin(), ms.end());
        t.maxMs = *std::max_element(ms.begin(), ms.end());
    }
    return t;
}

} // namespace vkface::tools
