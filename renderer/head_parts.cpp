// The reference head's separate parts: teeth and gums, the tongue, the eyes with their sockets, and the
// ears (head_model.hpp).
#include "renderer/head_math.hpp"
#include "renderer/head_model.hpp"

#include <cmath>

namespace vkface::renderer::head {

namespace {

constexpr int kTeethPerSide = 5;
constexpr int kToothAround = 10, kToothRings = 5;
constexpr int kGumAlong = 28, kGumAcross = 6;
constexpr int kTongueAlong = 18, kTongueAround = 14;
constexpr int kEyeSegments = 20;
constexpr float kEyeRings[] = {0.06f, 0.115f, 0.17f, 0.30f, 0.44f, 0.50f, 0.56f, 0.75f, 1.1f, 1.5f, 2.0f, 2.6f};

float sgnPow(float v, float e) {
    return std::copysign(std::pow(std::abs(v), e), v);
}

} // namespace

void HeadModel::buildTeeth() {
    const Dimensions& d = dims_;
    const float slitZ = faceZ(0.0f, d.mouthY, 0.5f);
    struct Arch {
        Part part;
        float frontZ, curvature, edgeY;
        float widths[kTeethPerSide], heights[kTeethPerSide], thickness[kTeethPerSide];
        float direction; // +1 crowns grow up from the edge (upper teeth's roots are up), −1 down
    };
    const float s = d.mouthHalfWidth / 0.0245f;
    const Arch arches[2] = {
        {Part::UpperTeeth,
         slitZ - 0.0042f,
         34.0f / s,
         d.mouthY - 0.0005f,
         {0.0086f, 0.0068f, 0.0078f, 0.0072f, 0.0068f},
         {0.0105f, 0.0092f, 0.0105f, 0.0085f, 0.0080f},
         {0.0065f, 0.0060f, 0.0078f, 0.0085f, 0.0090f},
         1.0f},
        {Part::LowerTeeth,
         slitZ - 0.0097f,
         38.0f / s,
         d.mouthY + 0.0012f,
         {0.0054f, 0.0059f, 0.0068f, 0.0071f, 0.0072f},
         {0.0092f, 0.0090f, 0.0100f, 0.0085f, 0.0080f},
         {0.0055f, 0.0058f, 0.0072f, 0.0080f, 0.0085f},
         -1.0f},
    };
    for (const Arch& arch : arches) {
        auto archZ = [&](float x) { return arch.frontZ - arch.curvature * x * x; };
        // x at arc length `sigma` from the midline (signed).
        auto xAt = [&](float sigma) {
            float x = 0.0f, travelled = 0.0f;
            const float step = 0.0001f;
            while (travelled < std::abs(sigma)) {
                const float slope = 2.0f * arch.curvature * x;
                travelled += step * std::sqrt(1.0f + slope * slope);
                x += step;
            }
            return std::copysign(x, sigma);
        };
        beginPart(arch.part == Part::UpperTeeth ? "upper teeth" : "lower teeth");
        float along = 0.0f;
        float lastEdge = 0.0f;
        for (int t = 0; t < kTeethPerSide; ++t) {
            const float w = arch.widths[t];
            for (float sideSign : {1.0f, -1.0f}) {
                const float x = xAt(sideSign * (along + 0.5f * w));
                const glm::vec3 tangent = glm::normalize(glm::vec3(1.0f, 0.0f, -2.0f * arch.curvature * x));
                const glm::vec3 outward(-tangent.z, 0.0f, tangent.x);
                const float h = arch.heights[t];
                const glm::vec3 centre(x, arch.edgeY + arch.direction * 0.5f * h, archZ(x) - 0.5f * arch.thickness[t]);
                const std::uint32_t base = static_cast<std::uint32_t>(vertices_.size());
                const std::uint32_t bottom = addVertex(arch.part, centre - glm::vec3(0.0f, 0.5f * h, 0.0f));
                for (int r = 1; r < kToothRings; ++r) {
                    const float phi = -0.5f * kPi + kPi * float(r) / kToothRings;
                    // The biting edge is thinner than the neck.
                    const float edgeSide =
                        arch.direction > 0 ? (1.0f - std::sin(phi)) * 0.5f : (1.0f + std::sin(phi)) * 0.5f;
                    const float thick = 0.5f * arch.thickness[t] * (1.0f - 0.45f * edgeSide);
                    for (int a = 0; a < kToothAround; ++a) {
                        const float theta = 2.0f * kPi * float(a) / kToothAround;
                        const float e = 0.45f;
                        const float cx = sgnPow(std::cos(phi), e) * sgnPow(std::cos(theta), e);
                        const float cz = sgnPow(std::cos(phi), e) * sgnPow(std::sin(theta), e);
                        const float cy = sgnPow(std::sin(phi), e);
                        addVertex(arch.part, centre + tangent * (0.47f * w * cx) + outward * (thick * cz) +
                                                 glm::vec3(0.0f, 0.5f * h * cy, 0.0f));
                    }
                }
                const std::uint32_t top = addVertex(arch.part, centre + glm::vec3(0.0f, 0.5f * h, 0.0f));
                addClosedTube(base + 1, kToothRings - 1, kToothAround, bottom, top);
            }
            along += w;
            lastEdge = along;
        }
        endPart();

        // The gum ridge along the arch over the teeth's necks.
        beginPart(arch.part == Part::UpperTeeth ? "upper gum" : "lower gum");
        const Part gum = arch.part == Part::UpperTeeth ? Part::UpperGum : Part::LowerGum;
        const float neckY = arch.edgeY + arch.direction * 0.0085f;
        std::vector<std::uint32_t> strip;
        for (int g = 0; g <= kGumAlong; ++g) {
            const float sigma = -lastEdge + 2.0f * lastEdge * float(g) / kGumAlong;
            const float x = xAt(sigma);
            const glm::vec3 tangent = glm::normalize(glm::vec3(1.0f, 0.0f, -2.0f * arch.curvature * x));
            const glm::vec3 outward(-tangent.z, 0.0f, tangent.x);
            const float thick = 0.0048f + 0.0012f * std::min(1.0f, std::abs(sigma) / lastEdge);
            const glm::vec3 centre(x, neckY + arch.direction * 0.0018f, archZ(x) - thick);
            for (int k = 0; k <= kGumAcross; ++k) {
                const float beta = kPi * float(k) / kGumAcross;
                const glm::vec3 p = centre + outward * ((thick + 0.0012f) * std::cos(beta)) +
                                    glm::vec3(0.0f, -arch.direction * 0.0035f * std::sin(beta), 0.0f);
                strip.push_back(addVertex(gum, p));
            }
        }
        for (int g = 0; g < kGumAlong; ++g) {
            for (int k = 0; k < kGumAcross; ++k) {
                const std::uint32_t a = strip[g * (kGumAcross + 1) + k], b = strip[(g + 1) * (kGumAcross + 1) + k];
                const std::uint32_t c = strip[(g + 1) * (kGumAcross + 1) + k + 1],
                                    e = strip[g * (kGumAcross + 1) + k + 1];
                if (arch.direction > 0) {
                    addTriangle(a, b, c);
                    addTriangle(a, c, e);
                } else {
                    addTriangle(a, c, b);
                    addTriangle(a, e, c);
                }
            }
        }
        endPart();
        parts_.back().doubleSided = true;
    }
}

void HeadModel::buildTongue() {
    beginPart("tongue");
    const std::uint32_t tip = addVertex(Part::Tongue, glm::vec3(-1.0f, 0.0f, 0.0f));
    const std::uint32_t first = static_cast<std::uint32_t>(vertices_.size());
    for (int i = 0; i < kTongueAlong; ++i) {
        const float u = (float(i) + 0.5f) / kTongueAlong;
        for (int k = 0; k < kTongueAround; ++k) {
            addVertex(Part::Tongue, glm::vec3(u, 2.0f * kPi * float(k) / kTongueAround, 0.0f));
        }
    }
    const std::uint32_t root = addVertex(Part::Tongue, glm::vec3(2.0f, 0.0f, 0.0f));
    addClosedTube(first, kTongueAlong, kTongueAround, tip, root);
    endPart();
}

void HeadModel::buildEyes() {
    const Dimensions& d = dims_;
    for (std::int8_t eye : {std::int8_t(1), std::int8_t(-1)}) {
        beginPart(eye > 0 ? "left eye" : "right eye");
        parts_.back().eyeball = eye;
        const glm::vec3 centre(eye * d.eyeX, 0.0f, d.eyeZ);
        auto point = [&](float theta, float phi) {
            // The cornea bulges 1 mm over the iris.
            const float bulge = theta < 0.55f ? 0.001f * std::pow(std::cos(theta / 0.55f * 0.5f * kPi), 2.0f) : 0.0f;
            const float r = d.eyeRadius + bulge;
            return centre +
                   r * glm::vec3(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
        };
        const std::uint32_t front = addVertex(Part::Eye, point(0.0f, 0.0f), 0, eye);
        const std::uint32_t first = static_cast<std::uint32_t>(vertices_.size());
        const int rings = static_cast<int>(std::size(kEyeRings));
        for (float theta : kEyeRings) {
            for (int s = 0; s < kEyeSegments; ++s) {
                addVertex(Part::Eye, point(theta, 2.0f * kPi * float(s) / kEyeSegments), 0, eye);
            }
        }
        const std::uint32_t back = addVertex(Part::Eye, point(kPi, 0.0f), 0, eye);
        addClosedTube(first, rings, kEyeSegments, front, back);
        endPart();

        // The socket behind the eyeball, just inside the lids: what shows between a lid's edge and the eye.
        beginPart(eye > 0 ? "left eye socket" : "right eye socket");
        constexpr float kSocketRings[] = {1.2f, 1.6f, 2.0f, 2.5f, 2.9f};
        const float socketRadius = d.lidRadius - 0.0004f;
        const std::uint32_t socketFirst = static_cast<std::uint32_t>(vertices_.size());
        for (float theta : kSocketRings) {
            for (int s = 0; s < kEyeSegments; ++s) {
                const float phi = 2.0f * kPi * float(s) / kEyeSegments;
                // Wider than the eyeball, to reach behind the corners of the eye, and never in front of the skin.
                glm::vec3 p = centre + socketRadius * glm::vec3(1.3f * std::sin(theta) * std::cos(phi),
                                                                std::sin(theta) * std::sin(phi), std::cos(theta));
                p.z = std::min(p.z, surfaceZ(p.x, p.y) - 0.0006f);
                addVertex(Part::EyeSocket, p, 0, eye);
            }
        }
        const std::uint32_t socketBack =
            addVertex(Part::EyeSocket, centre - glm::vec3(0.0f, 0.0f, socketRadius), 0, eye);
        auto socket = [&](int r, int s) { return socketFirst + std::uint32_t(r * kEyeSegments + (s % kEyeSegments)); };
        const int socketRings = static_cast<int>(std::size(kSocketRings));
        // Facing inward, towards the eyeball.
        for (int s = 0; s < kEyeSegments; ++s) {
            for (int r = 0; r + 1 < socketRings; ++r) {
                addTriangle(socket(r, s), socket(r + 1, s + 1), socket(r + 1, s));
                addTriangle(socket(r, s), socket(r, s + 1), socket(r + 1, s + 1));
            }
            addTriangle(socketBack, socket(socketRings - 1, s), socket(socketRings - 1, s + 1));
        }
        endPart();
        parts_.back().doubleSided = true;
    }
}

void HeadModel::buildEars() {
    const Dimensions& d = dims_;
    constexpr int kAround = 20, kRings = 8;
    for (float side : {1.0f, -1.0f}) {
        beginPart(side > 0 ? "left ear" : "right ear");
        const glm::vec3 centre(side * 0.97f * d.skullX, -0.014f, -0.014f);
        // The ear's plane faces outward and a little forward; its long axis leans back.
        const glm::vec3 normal = glm::normalize(glm::vec3(side, 0.0f, 0.35f));
        const glm::vec3 upAxis = glm::normalize(glm::vec3(0.0f, 1.0f, -0.25f));
        const glm::vec3 backAxis = glm::normalize(glm::cross(normal, upAxis)) * side;
        auto point = [&](float phi, float theta) {
            const float e = 0.6f;
            const float cx = sgnPow(std::cos(phi), e) * sgnPow(std::cos(theta), e);
            const float cy = sgnPow(std::cos(phi), e) * sgnPow(std::sin(theta), e);
            const float cz = sgnPow(std::sin(phi), e);
            // The outer face is cupped (the concha); the rim stays full.
            const float radial = std::min(1.0f, cx * cx + cy * cy);
            const float cup = cz > 0.0f ? 0.0045f * (1.0f - radial) : 0.0f;
            return centre + backAxis * (0.017f * cx - 0.004f) + upAxis * (0.030f * cy) + normal * (0.0065f * cz - cup);
        };
        const std::uint32_t bottom = addVertex(Part::Ear, point(-0.5f * kPi, 0.0f));
        const std::uint32_t first = static_cast<std::uint32_t>(vertices_.size());
        for (int r = 1; r < kRings; ++r) {
            const float phi = -0.5f * kPi + kPi * float(r) / kRings;
            for (int a = 0; a < kAround; ++a) {
                addVertex(Part::Ear, point(phi, 2.0f * kPi * float(a) / kAround));
            }
        }
        const std::uint32_t top = addVertex(Part::Ear, point(0.5f * kPi, 0.0f));
        addClosedTube(first, kRings - 1, kAround, bottom, top);
        endPart();
    }
}

} // namespace vkface::renderer::head
