// Wall-clock timing for benchmarks: the median of repeated runs after warm-up.
#pragma once

#include "core/result.hpp"

#include <chrono>
#include <functional>
#include <vector>

namespace vkface::tools {

struct Timing {
    double medianMs = 0, minMs = 0, maxMs = 0;
    std::size_t runs = 0;
};

// Runs `body` `warmup` times untimed, then `runs` times timed; stops at the first error.
Result<Timing> timeRuns(std::size_t warmup, std::size_t runs, const std::function<Result<void>()>& body);
// Times two bodies in alternation (a, b, a, b, ...) after `warmup` untimed runs of each, so that a machine
// whose speed drifts (shared, throttled) slows both alike: for comparing them, e.g. with and without the
// profiler.
Result<std::pair<Timing, Timing>> timeAlternating(std::size_t warmup, std::size_t runs,
                                                  const std::function<Result<void>()>& a,
                                                  const std::function<Result<void>()>& b);

} // namespace vkface::tools
