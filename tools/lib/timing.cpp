#include "tools/lib/timing.hpp"

#include "engine/profiler.hpp"
#include "tools/lib/progress.hpp"

#include <algorithm>

namespace vkface::tools {

namespace {

Result<double> timeOnce(const std::function<Result<void>()>& body) {
    const auto start = std::chrono::steady_clock::now();
    VKFACE_TRY(body());
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

Timing summarize(const std::vector<double>& ms) {
    Timing t;
    t.runs = ms.size();
    if (!ms.empty()) {
        t.medianMs = median(ms);
        t.minMs = *std::min_element(ms.begin(), ms.end());
        t.maxMs = *std::max_element(ms.begin(), ms.end());
    }
    return t;
}

} // namespace

Result<std::pair<Timing, Timing>> timeAlternating(std::size_t warmup, std::size_t runs,
                                                  const std::function<Result<void>()>& a,
                                                  const std::function<Result<void>()>& b) {
    Progress progress("timing", warmup + runs, "runs"); // a run here is one of a and one of b
    for (std::size_t i = 0; i < warmup; ++i) {
        VKFACE_TRY(a());
        VKFACE_TRY(b());
        progress.update(i + 1);
    }
    std::vector<double> msA, msB;
    for (std::size_t i = 0; i < runs; ++i) {
        VKFACE_ASSIGN(double ta, timeOnce(a));
        VKFACE_ASSIGN(double tb, timeOnce(b));
        msA.push_back(ta);
        msB.push_back(tb);
        progress.update(warmup + i + 1);
    }
    return std::pair{summarize(msA), summarize(msB)};
}

Result<Timing> timeRuns(std::size_t warmup, std::size_t runs, const std::function<Result<void>()>& body) {
    Progress progress("timing", warmup + runs, "runs");
    for (std::size_t i = 0; i < warmup; ++i) {
        VKFACE_TRY(body());
        progress.update(i + 1);
    }
    std::vector<double> ms;
    for (std::size_t i = 0; i < runs; ++i) {
        VKFACE_ASSIGN(double t, timeOnce(body));
        ms.push_back(t);
        progress.update(warmup + i + 1);
    }
    return summarize(ms);
}

} // namespace vkface::tools
