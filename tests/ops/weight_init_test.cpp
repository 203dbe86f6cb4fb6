#include "engine/ops/weight_init.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace vkface {
namespace {

using ops::WeightInit;

TEST(WeightInit, SameSeedSameWeightsOtherSeedOthers) {
    const auto a = ops::initialWeights(WeightInit::He, 1000, 75, 32, 7);
    const auto b = ops::initialWeights(WeightInit::He, 1000, 75, 32, 7);
    const auto c = ops::initialWeights(WeightInit::He, 1000, 75, 32, 8);
    EXPECT_EQ(a, b);
    EXPECT_NE(a, c);
}

TEST(WeightInit, VarianceAndBoundAreTheRules) {
    struct Case {
        WeightInit kind;
        std::uint32_t fanIn, fanOut;
        double variance;
    };
    for (const Case& t : {Case{WeightInit::He, 108, 1152, 2.0 / 108}, Case{WeightInit::Xavier, 1000, 57, 2.0 / 1057}}) {
        const std::size_t count = 200000;
        const auto w = ops::initialWeights(t.kind, count, t.fanIn, t.fanOut, 3);
        const double bound = std::sqrt(3.0 * t.variance);
        double sum = 0, sq = 0;
        for (float v : w) {
            EXPECT_LE(std::abs(v), bound);
            sum += v;
            sq += double(v) * v;
        }
        const double mean = sum / count, variance = sq / count - mean * mean;
        // The sample mean's standard error is sqrt(variance / count); the variance's about variance * 0.0020.
        EXPECT_LT(std::abs(mean), 5 * std::sqrt(t.variance / count));
        EXPECT_NEAR(variance, t.variance, 0.01 * t.variance);
    }
}

} // namespace
} // namespace vkface
