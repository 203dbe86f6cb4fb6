// A monotone, piecewise-linear map between two time axes (seconds): through knots (x_k, y_k) with x
// strictly increasing and y nondecreasing, clamped to the first and last knot's y beyond them. The
// aligner's result maps subject time to reference time; the test corpus maps warped time to original time.
#pragma once

#include "core/result.hpp"

#include <span>
#include <vector>

namespace vkface::align {

class TimeMap {
public:
    TimeMap() = default;
    // Errors unless there is at least one knot, the values are finite, x strictly increases and y does not
    // decrease.
    static Result<TimeMap> fromKnots(std::vector<double> x, std::vector<double> y);

    double operator()(double x) const;
    // The map from y back to x; needs y strictly increasing (else a flat piece has no single inverse).
    Result<TimeMap> inverse() const;

    std::span<const double> x() const { return x_; }
    std::span<const double> y() const { return y_; }
    bool empty() const { return x_.empty(); }

private:
    std::vector<double> x_;
    std::vector<double> y_;
};

} // namespace vkface::align
