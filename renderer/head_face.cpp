// The reference head's face surface: the relief z(x, y) of the face patch over the skull-and-neck base,
// which side of the mouth a point belongs to, and the eyelids' sliding over the eyeballs.
#include "renderer/head_math.hpp"
#include "renderer/head_model.hpp"

#include <array>

namespace vkface::renderer::head {

namespace {

float curve(std::span<const glm::vec2> knots, float t) {
    if (t <= knots.front().x) {
        return knots.front().y;
    }
    if (t >= knots.back().x) {
        return knots.back().y;
    }
    std::size_t i = 0;
    while (knots[i + 1].x < t) {
        ++i;
    }
    // Monotone cubic (Fritsch–Carlson) so the profiles never overshoot between knots.
    auto slope = [&](std::size_t k) {
        if (k == 0 || k + 1 >= knots.size()) {
            const std::size_t a = k == 0 ? 0 : k - 1;
            return (knots[a + 1].y - knots[a].y) / (knots[a + 1].x - knots[a].x);
        }
        const float s0 = (knots[k].y - knots[k - 1].y) / (knots[k].x - knots[k - 1].x);
        const float s1 = (knots[k + 1].y - knots[k].y) / (knots[k + 1].x - knots[k].x);
        return s0 * s1 <= 0.0f ? 0.0f : 2.0f / (1.0f / s0 + 1.0f / s1);
    };
    const float h = knots[i + 1].x - knots[i].x;
    const float u = (t - knots[i].x) / h;
    const float m1 = slope(i) * h, m2 = slope(i + 1) * h;
    const float u2 = u * u, u3 = u2 * u;
    return (2 * u3 - 3 * u2 + 1) * knots[i].y + (u3 - 2 * u2 + u) * m1 + (-2 * u3 + 3 * u2) * knots[i + 1].y +
           (u3 - u2) * m2;
}

// The lips' forward relief along the middle of the mouth, by distance from the slit (metres).
constexpr std::array<glm::vec2, 9> kUpperLip = {{{0.0f, 0.0050f},
                                                 {0.0020f, 0.0078f},
                                                 {0.0040f, 0.0086f},
                                                 {0.0070f, 0.0080f},
                                                 {0.0095f, 0.0068f},
                                                 {0.0130f, 0.0058f},
                                                 {0.0190f, 0.0040f},
                                                 {0.0240f, 0.0010f},
                                                 {0.0300f, 0.0f}}};
constexpr std::array<glm::vec2, 9> kLowerLip = {{{0.0f, 0.0044f},
                                                 {0.0020f, 0.0072f},
                                                 {0.0045f, 0.0085f},
                                                 {0.0080f, 0.0075f},
                                                 {0.0105f, 0.0052f},
                                                 {0.0150f, 0.0012f},
                                                 {0.0180f, -0.0006f},
                                                 {0.0240f, 0.0f},
                                                 {0.0300f, 0.0f}}};

} // namespace

float HeadModel::patchHalfWidth(float y) const {
    const Dimensions& d = dims_;
    const float ax = d.skullX * (1.0f - d.jawTaper * smoothstep(-0.02f, -0.13f, y));
    const float ay = y > d.centre.y ? d.skullUp : d.skullDown;
    const float eta = (y - d.centre.y) / ay;
    return 0.86f * ax * std::sqrt(std::max(0.04f, 1.0f - eta * eta));
}

float HeadModel::upperness(float x, float y, int side) const {
    if (side != 0) {
        return side > 0 ? 1.0f : 0.0f;
    }
    const float width = 0.0004f + 0.35f * std::max(0.0f, std::abs(x) - dims_.mouthHalfWidth);
    return 0.5f + 0.5f * std::tanh((y - dims_.mouthY) / width);
}

float HeadModel::eyelidShift(float x, float y, int side, const Controls& c) const {
    const Dimensions& d = dims_;
    const int eye = x >= 0.0f ? 0 : 1;
    const float centre = 0.5f * (d.eyeInner + d.eyeOuter);
    const float half = 0.5f * (d.eyeOuter - d.eyeInner);
    const float s = (std::abs(x) - centre) / half;
    if (std::abs(s) >= 1.0f) {
        return 0.0f;
    }
    const float hu = d.lidUp * std::pow(1.0f - s * s, 0.7f);
    const float hl = d.lidDown * std::pow(1.0f - s * s, 0.8f);
    const bool upper = side != 0 ? side > 0 : y >= 0.0f;
    if (upper) {
        // Closed, the upper lid's edge meets the raised lower lid a little below the eye's middle.
        const float shift = hu - c.upperLidClose[eye] * (hu + 0.55f * hl);
        return shift * fall(y / 0.012f);
    }
    const float shift = -hl + c.lowerLidRaise[eye] * 0.45f * hl;
    return shift * fall(-y / 0.010f);
}

float HeadModel::faceZ(float x, float y, float upper) const {
    const Dimensions& d = dims_;
    const float base = baseZ(x, y);
    const float half = patchHalfWidth(y);
    const float mask = (1.0f - smoothstep(0.6f, 1.0f, std::abs(x) / half)) *
                       smoothstep(d.bottomY, d.bottomY + 0.010f, y) * (1.0f - smoothstep(d.topY - 0.018f, d.topY, y));
    if (mask <= 0.0f) {
        return base;
    }
    const std::array<glm::vec2, 12> profile = {{{d.bottomY, 0.060f},
                                                {d.chinY - 0.010f, 0.078f},
                                                {d.chinY, 0.088f},
                                                {d.mouthY - 0.018f, 0.090f},
                                                {d.mouthY, 0.093f},
                                                {d.noseTipY - 0.012f, 0.093f},
                                                {d.noseTipY, 0.092f},
                                                {-0.015f, 0.090f},
                                                {0.0f, 0.088f},
                                                {0.020f, 0.091f},
                                                {0.045f, 0.089f},
                                                {d.topY, 0.080f}}};
    const float ax = std::abs(x);
    float relief = (curve(profile, y) - baseZ(0.0f, y)) * gauss(x, 0.05f);

    // Brow ridge, eye sockets, cheeks and cheekbones.
    relief += 0.0035f * gauss(y - 0.019f, 0.0075f) * gauss(ax - 0.028f, 0.020f);
    relief -= 0.0070f * gauss2(ax - d.eyeX, y - 0.002f, 0.012f, 0.010f);
    relief += 0.0070f * gauss2(ax - 0.043f, y + 0.024f, 0.015f, 0.015f);
    relief += 0.0040f * gauss2(ax - 0.050f, y + 0.008f, 0.012f, 0.008f);

    // Nose: a ridge from between the eyes to a rounded tip, a steep underside to the lip, and the alae.
    const float root = 0.004f, tip = d.noseTipY;
    const float sub = tip - 0.013f * (0.7f + 0.3f * d.noseLength);
    const float projection = 0.023f * (0.8f + 0.2f * d.noseLength);
    float ridge;
    if (y >= root) {
        ridge = 0.0035f * gauss(y - root, 0.006f);
    } else if (y >= tip) {
        ridge = 0.0035f + (projection - 0.0035f) * std::pow((root - y) / (root - tip), 1.5f);
    } else if (y >= sub) {
        const float q = (tip - y) / (tip - sub);
        ridge = 0.003f + (projection - 0.003f) * std::sqrt(std::max(0.0f, 1.0f - q * q));
    } else {
        ridge = 0.003f * gauss(y - sub, 0.003f);
    }
    const float width = d.noseWidth * (0.0052f + 0.0042f * smoothstep(root, tip, y));
    relief += ridge * gauss(x, width);
    relief += 0.0075f * gauss2(ax - 0.0125f * d.noseWidth, y - (tip - 0.006f), 0.0045f * d.noseWidth, 0.0045f);

    // Lips, by distance from the slit; the upper formula above it, the lower below (blended beyond the corners).
    const float dy = y - d.mouthY;
    const float s = std::min(ax / d.mouthHalfWidth, 1.0f);
    const float lateral = std::pow(std::max(0.0f, std::cos(0.5f * kPi * s)), 0.7f);
    const float around = gauss(x, d.mouthHalfWidth * 1.1f);
    const float lipUpper = curve(kUpperLip, std::max(dy, 0.0f)) * (0.35f * around + 0.65f * lateral);
    const float lipLower = curve(kLowerLip, std::max(-dy, 0.0f)) * (0.35f * around + 0.65f * lateral);
    relief += d.lipFullness * (upper * lipUpper + (1.0f - upper) * lipLower);
    relief += 0.0007f * gauss(ax - 0.0048f, 0.0018f) * smoothstep(0.006f, 0.010f, dy) *
              (1.0f - smoothstep(0.016f, 0.022f, dy));
    relief -= 0.0015f * gauss2(ax - d.mouthHalfWidth, dy, 0.0035f, 0.003f);
    // Chin.
    relief += 0.0090f * gauss2(x, y - d.chinY, 0.017f, 0.011f);

    float z = base + mask * relief;

    // The lids lie on a sphere around each eyeball.
    const float ex = x >= 0.0f ? d.eyeX : -d.eyeX;
    const float r = std::hypot(x - ex, y);
    if (r < d.lidRadius) {
        const float lid = d.eyeZ + std::sqrt(d.lidRadius * d.lidRadius - r * r);
        const float w = 1.0f - smoothstep(0.70f * d.lidRadius, 0.98f * d.lidRadius, r);
        z = lerp(z, lid, w);
    }
    return z;
}

} // namespace vkface::renderer::head
