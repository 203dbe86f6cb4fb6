#include "engine/ops/weight_init.hpp"

#include "core/check.hpp"

#include <cmath>
#include <random>

namespace vkface::ops {

std::vector<float> initialWeights(WeightInit kind, std::size_t count, std::uint32_t fanIn, std::uint32_t fanOut,
                                  std::uint64_t seed) {
    VKFACE_CHECK(fanIn > 0 && fanOut > 0);
    const double bound = kind == WeightInit::He ? std::sqrt(6.0 / fanIn) : std::sqrt(6.0 / (double(fanIn) + fanOut));
    std::mt19937_64 rng(seed);
    std::vector<float> w(count);
    for (float& v : w) {
        // 53 random bits to a double in [0, 1), then to [-bound, bound).
        const double u = double(rng() >> 11) * 0x1.0p-53;
        v = static_cast<float>((2.0 * u - 1.0) * bound);
    }
    return w;
}

} // namespace vkface::ops
