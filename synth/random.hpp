// The synthetic user's own random numbers: SplitMix64, with fixed conversions to floats, so a seed gives the
// same performance, subject and conditions with every standard library (std:: distributions differ between
// them). Streams are derived by hashing a seed with labels (`derive`), so adding a draw to one part of a
// performance does not shift the numbers of another.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <initializer_list>

namespace vkface::synth {

constexpr std::uint64_t mix64(std::uint64_t z) {
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

// A seed for the stream named by `labels` (e.g. {identity seed, session, kSlippageStream}).
constexpr std::uint64_t derive(std::uint64_t seed, std::initializer_list<std::uint64_t> labels) {
    std::uint64_t h = mix64(seed + 0x9e3779b97f4a7c15ULL);
    for (std::uint64_t label : labels) {
        h = mix64(h ^ (label + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2)));
    }
    return h;
}

class Random {
public:
    explicit Random(std::uint64_t seed)
        : state_(seed) {}

    std::uint64_t next() {
        state_ += 0x9e3779b97f4a7c15ULL;
        return mix64(state_);
    }
    std::uint32_t next32() { return static_cast<std::uint32_t>(next() >> 32); }
    // [0, 1) with 53 bits.
    double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
    float uniformf(float lo, float hi) { return static_cast<float>(uniform(lo, hi)); }
    bool chance(double p) { return uniform() < p; }
    // [0, n), n > 0; the tiny modulo bias does not matter here.
    std::size_t index(std::size_t n) { return static_cast<std::size_t>(next() % n); }
    // Exponential with the given mean (inter-event times of a Poisson process).
    double exponential(double mean) { return -mean * std::log1p(-uniform()); }

private:
    std::uint64_t state_;
};

} // namespace vkface::synth
