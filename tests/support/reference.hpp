// Comparison of kernel outputs with double-precision CPU references.
//
// The error of an output is measured relative to its magnitude: |gpu - ref| / magnitude, where magnitude is
// the sum of the absolute values of the terms that make up the output (for a dot product, Σ|w·x| + |b|;
// for an elementwise op, |ref|). That is the quantity the forward error of a floating-point sum is bounded
// by, so cancellation near zero is not mistaken for error. A NaN or infinity where the reference is finite
// always fails, as does a poisoned (never written) element.
#pragma once

#include <cstdint>
#include <random>
#include <span>
#include <string>
#include <vector>

namespace vkface::testing {

struct Reference {
    std::vector<double> value;
    std::vector<double> magnitude;
};

struct Comparison {
    double maxRelError = 0;
    std::size_t worstIndex = 0;
    std::size_t nonFinite = 0; // outputs that are NaN or infinite where the reference is finite
    bool passed(double tolerance) const { return nonFinite == 0 && maxRelError <= tolerance; }
    std::string describe(std::span<const float> gpu, const Reference& ref) const;
};

Comparison compare(std::span<const float> gpu, const Reference& ref);

// Uniform values in [lo, hi) from a fixed seed, so a failure reproduces.
std::vector<float> randomUniform(std::size_t count, float lo, float hi, std::uint32_t seed);

} // namespace vkface::testing

#define EXPECT_MATCHES_REFERENCE(gpu, ref, tolerance)                                                                  \
    do {                                                                                                               \
        const ::vkface::testing::Comparison vkfaceCmp = ::vkface::testing::compare((gpu), (ref));                      \
        EXPECT_TRUE(vkfaceCmp.passed(tolerance))                                                                       \
            << "tolerance " << (tolerance) << ": " << vkfaceCmp.describe((gpu), (ref));                                \
    } while (false)
