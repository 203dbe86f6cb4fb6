#include "stream/one_euro.hpp"

#include <fmt/format.h>

#include <cmath>
#include <numbers>

namespace vkface::stream {

namespace {

// The smoothing factor of a first-order low-pass with this cutoff, for a sample `dt` seconds after the last.
double alpha(double cutoff, double dt) {
    const double tau = 1.0 / (2.0 * std::numbers::pi * cutoff);
    return 1.0 / (1.0 + tau / dt);
}

} // namespace

Result<void> checkOneEuroParams(const OneEuroParams& p) {
    if (!(std::isfinite(p.minCutoff) && p.minCutoff > 0.0)) {
        return makeError(
            fmt::format("the One Euro filter's min cutoff must be a positive number of Hz, got {}", p.minCutoff));
    }
    if (!(std::isfinite(p.beta) && p.beta >= 0.0)) {
        return makeError(fmt::format("the One Euro filter's beta must be 0 or more, got {}", p.beta));
    }
    if (!(std::isfinite(p.dCutoff) && p.dCutoff > 0.0)) {
        return makeError(
            fmt::format("the One Euro filter's d cutoff must be a positive number of Hz, got {}", p.dCutoff));
    }
    return {};
}

double OneEuroFilter::filter(double x, double time) {
    if (!started_) {
        started_ = true;
        x_ = x;
        dx_ = 0.0;
        time_ = time;
        return x_;
    }
    const double dt = time - time_;
    if (!(dt > 0.0) || !std::isfinite(x)) {
        return x_;
    }
    time_ = time;
    // The speed is taken against the last output, and smoothed itself, so that jitter does not open the
    // cutoff (Casiez et al., section 4).
    const double dx = (x - x_) / dt;
    dx_ += alpha(params_.dCutoff, dt) * (dx - dx_);
    const double cutoff = params_.minCutoff + params_.beta * std::abs(dx_);
    x_ += alpha(cutoff, dt) * (x - x_);
    return x_;
}

Result<OutputShaper> OutputShaper::create(const ShapingOptions& options) {
    OutputShaper shaper;
    if (!options.remapFile.empty()) {
        VKFACE_ASSIGN(shaper.remap_, RangeRemap::load(options.remapFile));
    }
    if (options.smoothing) {
        VKFACE_TRY(checkOneEuroParams(*options.smoothing));
        shaper.smoothing_ = true;
        shaper.filters_.fill(OneEuroFilter(*options.smoothing));
    }
    return shaper;
}

void OutputShaper::apply(std::span<float, rig::kShapeCount> weights, double time) {
    if (remap_) {
        remap_->apply(weights);
    }
    if (smoothing_) {
        for (std::size_t i = 0; i < rig::kShapeCount; ++i) {
            weights[i] = static_cast<float>(filters_[i].filter(weights[i], time));
        }
    }
}

} // namespace vkface::stream
