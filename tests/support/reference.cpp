#include "tests/support/reference.hpp"

#include <cmath>
#include <fmt/format.h>

namespace vkface::testing {

Comparison compare(std::span<const float> gpu, const Reference& ref) {
    Comparison c;
    if (gpu.size() != ref.value.size() || ref.magnitude.size() != ref.value.size()) {
        c.nonFinite = std::max(gpu.size(), ref.value.size()) + 1;
        return c;
    }
    for (std::size_t i = 0; i < gpu.size(); ++i) {
        const double g = gpu[i];
        const double r = ref.value[i];
        if (!std::isfinite(g)) {
            if (std::isfinite(r) || std::isnan(g) != std::isnan(r)) {
                ++c.nonFinite;
                c.worstIndex = i;
            }
            continue;
        }
        const double scale = std::max(ref.magnitude[i], 1e-30);
        const double err = std::abs(g - r) / scale;
        if (!(err <= c.maxRelError)) {
            c.maxRelError = err;
            if (c.nonFinite == 0) {
                c.worstIndex = i;
            }
        }
    }
    return c;
}

std::string Comparison::describe(std::span<const float> gpu, const Reference& ref) const {
    if (gpu.size() != ref.value.size()) {
        return fmt::format("size mismatch: {} outputs, {} expected", gpu.size(), ref.value.size());
    }
    const std::size_t i = worstIndex;
    return fmt::format("{} non-finite outputs; max relative error {:.3g} at element {} (got {}, expected {}, "
                       "magnitude {})",
                       nonFinite, maxRelError, i, gpu.empty() ? 0.0f : gpu[i], ref.value.empty() ? 0.0 : ref.value[i],
                       ref.magnitude.empty() ? 0.0 : ref.magnitude[i]);
}

std::vector<float> randomUniform(std::size_t count, float lo, float hi, std::uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> dist(lo, hi);
    std::vector<float> out(count);
    for (float& v : out) {
        v = dist(rng);
    }
    return out;
}

} // namespace vkface::testing
