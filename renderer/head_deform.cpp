// How the reference head moves: the lid and lip controls, the cheeks, nose and brows, the jaw's rotation
// about its hinge, the tongue and the inside of the mouth. All displacements are in metres at control 1.
#include "renderer/head_math.hpp"
#include "renderer/head_model.hpp"

namespace vkface::renderer::head {

namespace {

constexpr float kJawAngle = 0.30f; // radians at jawOpen = 1: about 3 cm between the incisors

// An outward direction of the face at p, good enough to puff the cheeks along.
glm::vec3 outwardAt(const glm::vec3& p) {
    return glm::normalize(glm::vec3(p.x, 0.0f, std::max(p.z, 0.0f) + 0.02f));
}

} // namespace

glm::vec3 HeadModel::lipDisplacement(float x, float d, float up, const Controls& c) const {
    const float hw = dims_.mouthHalfWidth;
    // The corners' pull reaches beyond the lips (a Gaussian of 12 mm, cut where it is below 0.1 µm).
    if (std::abs(d) > 0.06f || std::abs(x) > hw + 0.06f) {
        return glm::vec3(0.0f);
    }
    const float e = std::hypot(x / (hw + 0.014f), d / (d >= 0.0f ? 0.024f : 0.028f));
    const float region = 1.0f - smoothstep(0.55f, 1.0f, e);
    const float low = 1.0f - up;
    const float s = x / hw;
    const float core = region * gauss(d, 0.010f);
    const float nearUpper = region * (1.0f - smoothstep(0.006f, 0.020f, d));
    const float nearLower = region * (1.0f - smoothstep(0.006f, 0.020f, -d));
    const float halves[2] = {smoothstep(-0.35f, 0.35f, s), 1.0f - smoothstep(-0.35f, 0.35f, s)};
    const float toSlit = up - low; // +1 above the slit, −1 below: "toward the slit" is −toSlit in y

    glm::vec3 out(0.0f);
    for (int side = 0; side < 2; ++side) {
        const float sign = side == 0 ? 1.0f : -1.0f;
        const float corner = gauss2(x - sign * hw, d, 0.012f, 0.012f);
        // Sized so that each shape at 0.7 changes the mouth camera's image more than a headset's slippage does
        // (tests/renderer/shape_visibility_test.cpp): a shape the camera cannot see cannot be learnt from it.
        out += corner * (c.cornerUp[side] * glm::vec3(sign * 0.0050f, 0.0110f, -0.0060f) +
                         c.cornerDown[side] * glm::vec3(sign * 0.0010f, -0.0090f, -0.0020f) +
                         c.cornerOut[side] * glm::vec3(sign * 0.0120f, -0.0020f, -0.0040f) +
                         c.cornerBack[side] * glm::vec3(sign * 0.0040f, 0.0010f, -0.0090f));
        const float h = halves[side];
        out += h * up * nearUpper * c.upperLipUp[side] * glm::vec3(0.0f, 0.0070f, 0.0015f);
        out += h * low * nearLower * c.lowerLipDown[side] * glm::vec3(0.0f, -0.0075f, 0.0010f);
        out += h * core * c.lipPress[side] * glm::vec3(0.0f, -toSlit * 0.0025f, -0.0030f);
        out += h * core * c.lipTighten[side] * glm::vec3(-sign * 0.0040f * std::abs(s), -toSlit * 0.0028f, -0.0020f);
    }
    out += region * c.pucker * glm::vec3(-x * 0.38f, -d * 0.15f, 0.0105f * gauss(d, 0.011f));
    out += region * c.funnel * glm::vec3(-x * 0.25f, toSlit * 0.0040f * gauss(d, 0.010f), 0.0070f * gauss(d, 0.012f));
    const float roll = gauss(std::abs(d) - 0.003f, 0.005f);
    out += up * region * roll * c.rollUpper * glm::vec3(0.0f, -0.0040f, -0.0080f);
    out += low * region * roll * c.rollLower * glm::vec3(0.0f, 0.0040f, -0.0080f);
    out += up * region * c.shrugUpper * glm::vec3(0.0f, 0.0030f, 0.0015f);
    out += low * region * c.shrugLower * glm::vec3(0.0f, 0.0040f, 0.0018f);
    out += region * c.mouthShift * glm::vec3(0.0080f, 0.0f, 0.0f);
    out += low * core * c.lowerLipBite * glm::vec3(0.0f, 0.0080f, -0.0100f);
    out += up * core * c.upperLipBite * glm::vec3(0.0f, -0.0045f, -0.0070f);
    out += low * region * gauss(d, 0.012f) * c.lipsClose * glm::vec3(0.0f, 0.0200f, 0.0035f);
    out += up * core * c.lipsClose * glm::vec3(0.0f, -0.0040f, 0.0f);
    return out;
}

glm::vec3 HeadModel::faceDisplacement(const glm::vec3& p, float x, float y, const Controls& c) const {
    const Dimensions& d = dims_;
    const float ax = std::abs(x);
    const int side = x >= 0.0f ? 0 : 1;
    const float sign = x >= 0.0f ? 1.0f : -1.0f;
    const float dy = y - d.mouthY;
    glm::vec3 out(0.0f);

    const glm::vec3 n = outwardAt(p);
    out += n * (0.011f * c.cheekPuff * gauss2(ax - 0.040f, dy - 0.006f, 0.016f, 0.016f));
    out -= n * (0.006f * c.cheekSuck * gauss2(ax - 0.040f, dy - 0.010f, 0.012f, 0.013f));
    out += n * (0.006f * c.jawClench * gauss2(ax - 0.058f, y + 0.060f, 0.010f, 0.016f));
    out += c.cheekRaise[side] * gauss2(ax - 0.038f, y + 0.020f, 0.014f, 0.011f) * glm::vec3(0.0f, 0.0040f, 0.0015f);
    // A raised cheek also bunches above and beside the mouth's corner (the nasolabial fold deepens): the part of
    // a cheek squint that a mouth camera sees.
    out += c.cheekRaise[side] * gauss2(ax - (d.mouthHalfWidth + 0.010f), dy - 0.014f, 0.009f, 0.010f) *
           glm::vec3(sign * 0.0010f, 0.0045f, 0.0060f);
    // The dimple: a small dent beside the corner as it is pulled back.
    out -= n * (0.0050f * c.cornerBack[side] * gauss2(ax - (d.mouthHalfWidth + 0.008f), dy, 0.004f, 0.005f));
    // Smiles lift the cheeks too.
    out += c.cornerUp[side] * gauss2(ax - 0.034f, dy - 0.026f, 0.012f, 0.012f) * glm::vec3(0.0f, 0.0030f, 0.0025f);
    out += c.noseSneer[side] * gauss2(ax - 0.011f, y - (d.noseTipY - 0.002f), 0.007f, 0.008f) *
           glm::vec3(sign * 0.0005f, 0.0032f, 0.0008f);
    out += c.noseSneer[side] * gauss2(ax - 0.012f, dy - 0.008f, 0.008f, 0.006f) * glm::vec3(0.0f, 0.0015f, 0.0f);
    out += c.shrugLower * gauss2(x, y - d.chinY, 0.014f, 0.010f) * glm::vec3(0.0f, 0.0030f, 0.0012f);

    // Brows; nothing within a few millimetres of the lids' edges moves with them.
    const float aboveLid = smoothstep(0.003f, 0.010f, y);
    out += aboveLid * c.browInnerUp[side] * gauss2(ax - 0.020f, y - 0.022f, 0.011f, 0.010f) *
           glm::vec3(0.0f, 0.0055f, 0.0008f);
    out += aboveLid * c.browOuterUp[side] * gauss2(ax - 0.044f, y - 0.019f, 0.011f, 0.010f) *
           glm::vec3(0.0f, 0.0055f, 0.0005f);
    out += aboveLid * c.browDown[side] * gauss2(ax - 0.028f, y - 0.021f, 0.016f, 0.010f) *
           glm::vec3(-sign * 0.0020f, -0.0045f, 0.0010f);
    return out;
}

float HeadModel::jawWeight(const glm::vec3& rest, float upper) const {
    const float front = smoothstep(-0.012f, 0.035f, rest.z);
    const float lateral = 1.0f - smoothstep(0.048f, 0.074f, std::abs(rest.x));
    const float neck = smoothstep(-0.19f, -0.13f, rest.y);
    return (1.0f - upper) * front * lateral * neck;
}

glm::vec3 HeadModel::jawTransform(const glm::vec3& p, float weight, const Controls& c) const {
    if (weight <= 0.0f) {
        return p;
    }
    const float angle = weight * c.jawOpen * kJawAngle;
    const glm::vec3 hinge(0.0f, dims_.jawHinge.x, dims_.jawHinge.y);
    const glm::vec3 q = p - hinge;
    const float cs = std::cos(angle), sn = std::sin(angle);
    const glm::vec3 rotated(q.x, q.y * cs - q.z * sn, q.y * sn + q.z * cs);
    return hinge + rotated + weight * glm::vec3(0.0080f * c.jawSide, 0.0f, 0.0065f * c.jawForward);
}

glm::vec3 HeadModel::skinPosition(std::size_t index, const Controls& c) const {
    const VertexInfo& v = vertices_[index];
    if (v.part == Part::SkinRing) {
        const glm::vec3 rest = v.param;
        const float up = upperness(rest.x, rest.y, 0);
        const glm::vec3 p =
            rest + lipDisplacement(rest.x, rest.y - dims_.mouthY, up, c) + faceDisplacement(rest, rest.x, rest.y, c);
        return jawTransform(p, jawWeight(rest, up), c);
    }
    const float x = v.param.x, y = v.param.y;
    const int mouthSide = v.eye == 0 ? v.side : 0;
    const float up = upperness(x, y, mouthSide);
    const int lidSide = v.eye != 0 ? v.side : 0;
    const float lidY = y + eyelidShift(x, y, lidSide, c);
    // Only the lids slide over the face; everywhere else the surface's z is the one at rest.
    glm::vec3 p(x, lidY, lidY == cache_[index].x ? cache_[index].y : faceZ(x, lidY, up));
    // Closed lips overlap by a hair, so nothing behind them shows through and they never share a position.
    p.y -= 0.0002f * float(mouthSide);
    const glm::vec3 rest(x, y, p.z);
    p += lipDisplacement(x, y - dims_.mouthY, up, c);
    p += faceDisplacement(rest, x, y, c);
    return jawTransform(p, jawWeight(rest, up), c);
}

glm::vec3 HeadModel::tonguePosition(const VertexInfo& v, const Controls& c) const {
    const Dimensions& d = dims_;
    const float slitZ = slitZ_;
    const glm::vec3 tip0(0.0f, d.mouthY - 0.0055f, slitZ - 0.0177f);
    const glm::vec3 root0(0.0f, d.mouthY - 0.021f, slitZ - 0.064f);
    auto centre = [&](float u) {
        const float front = 1.0f - u;
        glm::vec3 p =
            tip0 + (root0 - tip0) * u + glm::vec3(0.0f, 0.0045f * std::sin(kPi * u) * (1.0f - 0.3f * u), 0.0f);
        const glm::vec3 outTip(0.0f, d.mouthY - 0.0025f, slitZ + 0.020f);
        p += c.tongueOut * ((outTip - tip0) * std::pow(front, 0.9f) + glm::vec3(0.0f, 0.0f, 0.006f) * u);
        p += c.tongueUp * glm::vec3(0.0f, 0.013f, 0.004f) * front * front;
        p += c.tongueDown * glm::vec3(0.0f, -0.0045f, -0.002f) * (1.0f - 0.4f * u);
        p += c.tongueBack * glm::vec3(0.0f, 0.004f * std::sin(kPi * u) + 0.002f, -0.011f * (1.0f - 0.6f * u));
        return p;
    };
    const float u = v.param.x < 0.0f ? 0.0f : (v.param.x > 1.0f ? 1.0f : v.param.x);
    const float eps = 0.01f;
    const glm::vec3 tangent = glm::normalize(centre(std::min(u + eps, 1.0f)) - centre(std::max(u - eps, 0.0f)));
    const glm::vec3 lateral(1.0f, 0.0f, 0.0f);
    const glm::vec3 upDir = glm::normalize(glm::cross(lateral, tangent));
    glm::vec3 p = centre(u);
    if (v.param.x < 0.0f) {
        p -= tangent * 0.003f;
    } else if (v.param.x > 1.0f) {
        p += tangent * 0.004f;
    } else {
        const float front = 1.0f - u;
        const float grow = std::sqrt(std::sin(std::min(1.0f, (u + 0.04f) / 0.36f) * 0.5f * kPi));
        const float width =
            0.0205f * grow * (1.0f - 0.35f * smoothstep(0.7f, 1.0f, u)) * (1.0f - 0.30f * c.tongueOut * front);
        const float squash = (1.0f - 0.35f * c.tongueOut * front) * (1.0f - 0.3f * c.tongueDown) *
                             (1.0f + 0.35f * c.tongueBack * std::sin(kPi * u));
        const float top = 0.0075f * grow * squash, bottom = 0.0045f * grow;
        const float phi = v.param.y;
        const float sn = std::sin(phi);
        const float across = width * std::cos(phi);
        float lift = (sn >= 0.0f ? top : bottom) * sn;
        if (sn > 0.0f) {
            lift -= 0.0012f * gauss(across, 0.003f) * sn;
        }
        p += lateral * across + upDir * lift;
    }
    // The tip curls up and back about a point a third of the way along.
    if (c.tongueCurl > 0.0f && u < 0.35f) {
        const glm::vec3 pivot = centre(0.35f);
        const float angle = c.tongueCurl * 1.7f * std::pow(1.0f - u / 0.35f, 1.3f);
        const glm::vec3 q = p - pivot;
        const float cs = std::cos(angle), sn = std::sin(angle);
        p = pivot + glm::vec3(q.x, q.y * cs + q.z * sn, -q.y * sn + q.z * cs) +
            c.tongueCurl * glm::vec3(0.0f, 0.008f, 0.0f);
    }
    return jawTransform(p, 0.95f - 0.15f * u, c);
}

glm::vec3 HeadModel::bagRest(const VertexInfo& v) const {
    const int column = static_cast<int>(v.param.x);
    const float hw = dims_.mouthHalfWidth;
    // The pouch's sagittal profile (up, back) from the slit, in metres.
    static constexpr glm::vec3 kProfile[] = {
        {0.00f, 0.0f, 0.0f},         {0.06f, 0.0030f, -0.0020f},  {0.14f, 0.0080f, -0.0030f},
        {0.22f, 0.0140f, -0.0045f},  {0.30f, 0.0185f, -0.0110f},  {0.38f, 0.0200f, -0.0260f},
        {0.46f, 0.0160f, -0.0450f},  {0.54f, 0.0030f, -0.0560f},  {0.62f, -0.0120f, -0.0530f},
        {0.70f, -0.0230f, -0.0380f}, {0.78f, -0.0250f, -0.0200f}, {0.86f, -0.0170f, -0.0060f},
        {0.93f, -0.0080f, -0.0030f}, {1.00f, 0.0f, 0.0f}};
    auto profile = [&](float t) {
        std::size_t i = 0;
        while (kProfile[i + 1].x < t) {
            ++i;
        }
        const float f = (t - kProfile[i].x) / (kProfile[i + 1].x - kProfile[i].x);
        const float g = f * f * (3.0f - 2.0f * f);
        return glm::vec2(lerp(kProfile[i].y, kProfile[i + 1].y, g), lerp(kProfile[i].z, kProfile[i + 1].z, g));
    };
    const bool hub = v.param.z > 0.5f;
    const float t = hub ? 0.5f : v.param.y;
    const VertexInfo& front = vertices_[t < 0.5f ? slitUpper_[column] : slitLower_[column]];
    const float x0 = front.param.x;
    const float s = std::clamp(x0 / hw, -1.0f, 1.0f);
    const float amplitude = 0.3f + 0.7f * std::sqrt(std::max(0.0f, 1.0f - s * s));
    const glm::vec2 offset = profile(t) * amplitude;
    // The cavity is wider than the lips' opening, but only where it is deep enough to stay inside the cheeks.
    const float widen = hub ? 0.9f : 1.0f + 0.45f * smoothstep(0.008f, 0.030f, -offset.y);
    const glm::vec3 restFront(x0, front.param.y, faceZ(x0, front.param.y, t < 0.5f ? 1.0f : 0.0f));
    return glm::vec3(x0 * widen, restFront.y + offset.x, restFront.z + offset.y);
}

glm::vec3 HeadModel::bagPosition(std::size_t index, const Controls& c) const {
    const VertexInfo& v = vertices_[index];
    const float t = v.param.z > 0.5f ? 0.5f : v.param.y;
    const int column = static_cast<int>(v.param.x);
    const float x0 = vertices_[slitUpper_[column]].param.x;
    const glm::vec3 rest = cache_[index];
    // Near the lips the pouch moves as the lips do at its own place; deeper in, with the skull or the jaw.
    const float lips = 1.0f - smoothstep(0.08f, 0.30f, std::min(t, 1.0f - t));
    const glm::vec3 p = rest + lips * lipDisplacement(x0, rest.y - dims_.mouthY, t < 0.5f ? 1.0f : 0.0f, c);
    return jawTransform(p, smoothstep(0.45f, 0.62f, t), c);
}

} // namespace vkface::renderer::head
