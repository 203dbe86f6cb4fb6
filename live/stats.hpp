// What a run measures: latency samples per stage (median and 95th percentile), and, where the source knows
// the true weights (the synthetic user), the mean absolute error of the output against them, overall and per
// rig group.
#pragma once

#include "live/weights.hpp"

#include <array>
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

namespace vkface::live {

struct LatencySummary {
    std::size_t count = 0;
    double medianMs = 0;
    double p95Ms = 0;
    double maxMs = 0;
};

// Thread-safe: sinks add from their own threads.
class LatencySamples {
public:
    void add(std::int64_t ns);
    LatencySummary summary() const;
    // The summary of the samples added since the last call (for the status line).
    LatencySummary recent();

private:
    static LatencySummary summarize(std::vector<std::int64_t> samples);
    mutable std::mutex mutex_;
    std::vector<std::int64_t> all_;
    std::size_t recentStart_ = 0;
};

// The groups the error is reported in: the rig's four (rig/rig.hpp), disjoint; speech excludes the tongue.
constexpr std::size_t kGroupCount = 4;

struct ErrorSummary {
    std::uint64_t frames = 0;
    double overall = 0;                      // mean over frames and all 57 shapes
    std::array<double, kGroupCount> group{}; // indexed by rig::Group
    std::array<double, rig::kShapeCount> shape{};
};

class ErrorAccumulator {
public:
    void add(const RigWeights& predicted, const RigWeights& truth);
    ErrorSummary summary() const;
    std::uint64_t frames() const { return frames_; }

private:
    std::uint64_t frames_ = 0;
    std::array<double, rig::kShapeCount> sum_{};
};

// "0.123 overall; speech 0.1, tongue 0.2, FACS mouth 0.3, eye 0.4"
std::string describeError(const ErrorSummary& e);

// The process's CPU time (user and system), in seconds.
double processCpuSeconds();

} // namespace vkface::live
