// Small smooth functions the reference head's geometry is built from (head_model.cpp, head_deform.cpp).
#pragma once

#include <algorithm>
#include <cmath>

namespace vkface::renderer::head {

constexpr float kPi = 3.14159265358979f;

inline float smoothstep(float edge0, float edge1, float x) {
    const float t = std::clamp((x - edge0) / (edge1 - edge0), 0.0f, 1.0f);
    return t * t * (3.0f - 2.0f * t);
}

// exp(−x² / 2σ²)
inline float gauss(float x, float sigma) {
    return std::exp(-0.5f * (x * x) / (sigma * sigma));
}
inline float gauss2(float x, float y, float sx, float sy) {
    return gauss(x, sx) * gauss(y, sy);
}

// 1 at t ≤ 0, 0 at t ≥ 1, (1 − t)² between: the falloff of the lids' opening, with slope 0 at t = 1.
inline float fall(float t) {
    t = std::clamp(t, 0.0f, 1.0f);
    return (1.0f - t) * (1.0f - t);
}

inline float lerp(float a, float b, float t) {
    return a + (b - a) * t;
}

} // namespace vkface::renderer::head
