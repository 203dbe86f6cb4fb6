#include "align/time_map.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

namespace vkface::align {

Result<TimeMap> TimeMap::fromKnots(std::vector<double> x, std::vector<double> y) {
    if (x.empty() || x.size() != y.size()) {
        return makeError(
            fmt::format("a time map needs matching, non-empty knot lists (got {} and {})", x.size(), y.size()));
    }
    for (std::size_t k = 0; k < x.size(); ++k) {
        if (!std::isfinite(x[k]) || !std::isfinite(y[k])) {
            return makeError(fmt::format("time map knot {} is not finite ({}, {})", k, x[k], y[k]));
        }
        if (k > 0 && (x[k] <= x[k - 1] || y[k] < y[k - 1])) {
            return makeError(fmt::format("time map knots {} and {} are not monotone: ({}, {}) then ({}, {})", k - 1, k,
                                         x[k - 1], y[k - 1], x[k], y[k]));
        }
    }
    TimeMap map;
    map.x_ = std::move(x);
    map.y_ = std::move(y);
    return map;
}

double TimeMap::operator()(double x) const {
    VKFACE_CHECK(!x_.empty());
    if (x <= x_.front()) {
        return y_.front();
    }
    if (x >= x_.back()) {
        return y_.back();
    }
    const auto upper = static_cast<std::size_t>(std::upper_bound(x_.begin(), x_.end(), x) - x_.begin());
    const std::size_t lower = upper - 1;
    const double t = (x - x_[lower]) / (x_[upper] - x_[lower]);
    return y_[lower] + t * (y_[upper] - y_[lower]);
}

Result<TimeMap> TimeMap::inverse() const {
    for (std::size_t k = 1; k < y_.size(); ++k) {
        if (y_[k] <= y_[k - 1]) {
            return makeError(fmt::format("the time map is flat at y = {} s and has no inverse there", y_[k]));
        }
    }
    return fromKnots(y_, x_);
}

} // namespace vkface::align
