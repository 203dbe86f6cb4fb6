// A camera frame of random bytes in a layout, from a seed: the face model's tests feed these.
#pragma once

#include "engine/ops/preprocess.hpp"

#include <cstdint>
#include <random>
#include <vector>

namespace vkface::testing {

inline std::vector<std::uint8_t> randomFrame(const ops::FrameLayout& l, std::uint32_t seed) {
    std::vector<std::uint8_t> bytes(l.byteOffset + l.bytes());
    std::mt19937 rng(seed);
    for (auto& b : bytes) {
        b = static_cast<std::uint8_t>(rng() & 0xff);
    }
    return bytes;
}

} // namespace vkface::testing
