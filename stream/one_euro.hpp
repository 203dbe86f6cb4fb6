// Output smoothing: the One Euro filter (Casiez, Roussel and Vogel, "1€ Filter: A Simple Speed-based
// Low-pass Filter for Noisy Input in Interactive Systems", CHI 2012), one per weight, and the output shaping
// that `vkface run` and the senders share: the optional range remap (range_remap.hpp), then the optional
// filter. Both are off by default.
//
// The filter is a first-order low-pass whose cutoff rises with the signal's speed: at rest it cuts at
// minCutoff (less jitter), in fast motion at minCutoff + beta * |speed| (less lag). Times are seconds on a
// steady clock; the filter adapts to the actual interval between samples.
#pragma once

#include "core/result.hpp"
#include "rig/rig.hpp"
#include "stream/range_remap.hpp"

#include <array>
#include <optional>
#include <span>

namespace vkface::stream {

struct OneEuroParams {
    double minCutoff = 1.0; // Hz: the cutoff at rest; lower is smoother and slower
    // Cutoff gained per unit of speed (weight per second): with 0.5 a mouth opening in 0.1 s (speed 10)
    // is filtered at 6 Hz, about 27 ms of lag, where a still face is filtered at 1 Hz.
    double beta = 0.5;
    double dCutoff = 1.0; // Hz: the cutoff of the speed estimate
};

// An error when a parameter is not a positive finite number (beta may be 0).
Result<void> checkOneEuroParams(const OneEuroParams& params);

class OneEuroFilter {
public:
    OneEuroFilter() = default;
    explicit OneEuroFilter(const OneEuroParams& params)
        : params_(params) {}

    // The filtered value of `x` at `time`. The first sample passes through; a sample not later than the
    // previous one (a repeated or out-of-order time) returns the previous output unchanged.
    double filter(double x, double time);
    void reset() { started_ = false; }

private:
    OneEuroParams params_;
    bool started_ = false;
    double x_ = 0.0, dx_ = 0.0, time_ = 0.0;
};

struct ShapingOptions {
    std::optional<OneEuroParams> smoothing; // none: no smoothing
    std::string remapFile;                  // empty: no remap
};

class OutputShaper {
public:
    static Result<OutputShaper> create(const ShapingOptions& options);

    OutputShaper() = default; // shapes nothing

    // In place: the remap, then the filter. `time` in seconds, increasing from call to call.
    void apply(std::span<float, rig::kShapeCount> weights, double time);
    bool active() const { return remap_.has_value() || smoothing_; }

private:
    std::optional<RangeRemap> remap_;
    bool smoothing_ = false;
    std::array<OneEuroFilter, rig::kShapeCount> filters_;
};

} // namespace vkface::stream
