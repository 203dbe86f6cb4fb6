#include "renderer/reference_head.hpp"

#include "renderer/head_math.hpp"
#include "renderer/head_model.hpp"
#include "renderer/head_shapes.hpp"
#include "rig/rig.hpp"

#include <fmt/format.h>

#include <random>

namespace vkface::renderer {

namespace {

using head::gauss;
using head::gauss2;
using head::HeadModel;
using head::Part;
using head::smoothstep;

// Below this a shape's displacement of a vertex (10 µm, a tenth of a pixel in the mouth camera) is not stored.
constexpr float kDeltaEpsilon = 1e-5f;

glm::vec3 toLinear(const glm::vec3& srgb) {
    auto f = [](float c) { return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f); };
    return {f(srgb.r), f(srgb.g), f(srgb.b)};
}

glm::vec3 skinColor(float tone) {
    const glm::vec3 light(0.96f, 0.80f, 0.70f), medium(0.78f, 0.57f, 0.44f), dark(0.40f, 0.25f, 0.17f);
    return toLinear(tone < 0.5f ? glm::mix(light, medium, tone * 2.0f) : glm::mix(medium, dark, tone * 2.0f - 1.0f));
}

float luminance(const glm::vec3& c) {
    return glm::dot(c, glm::vec3(0.2126f, 0.7152f, 0.0722f));
}

VertexMaterial material(const glm::vec3& albedo, float roughness, float occlusion, float specular, float infrared,
                        float wrap) {
    VertexMaterial m;
    m.albedo = glm::vec4(albedo, roughness);
    m.extra = glm::vec4(occlusion, specular, infrared, wrap);
    return m;
}

// How far above the hairline a scalp point is: the line runs low at the back, rises over the ears and
// recedes a little at the temples.
float hairMask(const glm::vec3& p) {
    const float a = std::abs(std::atan2(p.x, p.z));
    const float line = a < 0.35f
                           ? 0.062f
                           : (a < 0.9f ? head::lerp(0.062f, 0.040f, (a - 0.35f) / 0.55f)
                                       : (a < 1.5f ? head::lerp(0.040f, 0.018f, (a - 0.9f) / 0.6f)
                                                   : head::lerp(0.018f, -0.060f, std::min(1.0f, (a - 1.5f) / 0.8f))));
    return smoothstep(line - 0.006f, line + 0.006f, p.y);
}

std::vector<VertexMaterial> materials(const HeadModel& model, const std::vector<glm::vec3>& neutral,
                                      const Appearance& a) {
    const head::Dimensions& d = model.dimensions();
    const glm::vec3 skin = skinColor(a.skinTone);
    const float skinLum = luminance(skin);
    const glm::vec3 lip = glm::mix(skin, toLinear(a.lipColor) * std::sqrt(skinLum / luminance(skinColor(0.3f))), 0.8f);
    const glm::vec3 hair = toLinear(a.hairColor);
    const glm::vec3 iris = toLinear(a.irisColor);
    const glm::vec3 gum = toLinear({0.83f, 0.47f, 0.47f});
    const glm::vec3 cavity = toLinear({0.45f, 0.13f, 0.13f});
    const glm::vec3 teeth = toLinear({0.93f, 0.89f, 0.80f});
    const glm::vec3 tongue = toLinear({0.78f, 0.38f, 0.38f});
    const float hw = d.mouthHalfWidth;

    std::vector<VertexMaterial> out(neutral.size());
    for (std::size_t i = 0; i < neutral.size(); ++i) {
        const head::VertexInfo& v = model.vertices()[i];
        const glm::vec3 p = neutral[i];
        VertexMaterial m;
        switch (v.part) {
        case Part::Skin:
        case Part::SkinRing: {
            const float x = v.part == Part::Skin ? v.param.x : p.x;
            const float y = v.part == Part::Skin ? v.param.y : p.y;
            const float ax = std::abs(x);
            const float dy = y - d.mouthY;
            glm::vec3 color = skin;
            float rough = 0.5f, ao = 1.0f, ir = 0.62f;
            // A little warmth on the cheeks and the nose's tip.
            const float flush = 0.6f * gauss2(ax - 0.042f, y + 0.025f, 0.014f, 0.012f) +
                                0.4f * gauss2(x, y - d.noseTipY, 0.006f, 0.006f);
            color *= glm::mix(glm::vec3(1.0f), glm::vec3(1.04f, 0.90f, 0.88f), flush);

            // Vermilion of the lips, with a cupid's bow on the upper lip.
            const float s = ax / hw;
            float bare = 0.0f; // the lips and a millimetre round them grow no hair
            if (s < 1.05f && std::abs(dy) < 0.015f) {
                const float bow = 0.0012f * gauss(ax - 0.0045f, 0.0025f) - 0.0008f * gauss(x, 0.0015f);
                const float top = d.upperLipHeight * (1.0f - 0.45f * s * s) + bow;
                const float bottom = d.lowerLipHeight * (1.0f - 0.5f * s * s);
                const float up = model.upperness(x, y, v.eye == 0 ? v.side : 0);
                const float inUpper = smoothstep(top + 0.0009f, top - 0.0009f, dy) * up;
                const float inLower = smoothstep(bottom + 0.0009f, bottom - 0.0009f, -dy) * (1.0f - up);
                const float w = (inUpper + inLower) * smoothstep(1.05f, 0.85f, s);
                bare =
                    (smoothstep(top + 0.002f, top, dy) * up + smoothstep(bottom + 0.002f, bottom, -dy) * (1.0f - up)) *
                    smoothstep(1.15f, 0.95f, s);
                color = glm::mix(color, lip, w);
                rough = head::lerp(rough, 0.38f, w);
                ir = head::lerp(ir, 0.5f, w);
                ao *= 1.0f - 0.35f * gauss(dy, 0.0008f) * smoothstep(1.1f, 0.8f, s);
            }
            // Nostrils.
            const float sub = d.noseTipY - 0.013f * (0.7f + 0.3f * d.noseLength);
            const float nostril = gauss2(ax - 0.0065f * d.noseWidth, y - (sub + 0.0025f), 0.0025f, 0.0018f);
            color *= 1.0f - 0.85f * nostril;
            ao *= 1.0f - 0.6f * nostril;
            // Brows: an arch over each eye, thinner towards its outer end.
            if (ax > 0.008f && ax < 0.058f && y > 0.008f && y < 0.035f) {
                const float t = (ax - 0.012f) / 0.042f;
                const float centre = 0.019f + 0.0045f * std::sin(head::kPi * std::clamp(t, 0.0f, 1.0f));
                const float thick = 0.0026f * (1.0f - 0.45f * std::clamp(t, 0.0f, 1.0f));
                const float brow = gauss(y - centre, thick) * smoothstep(-0.05f, 0.05f, t) * smoothstep(1.1f, 0.9f, t);
                color = glm::mix(color, hair, 0.85f * brow);
                rough = head::lerp(rough, 0.75f, brow);
                ir = head::lerp(ir, 0.35f, brow);
            }
            // Corners of the eyes.
            for (float cornerX : {d.eyeInner, d.eyeOuter}) {
                ao *= 1.0f - 0.3f * gauss2(ax - cornerX, y, 0.0015f, 0.0015f);
            }
            const float scalp = hairMask(p);
            color = glm::mix(color, hair, scalp);
            rough = head::lerp(rough, 0.7f, scalp);
            ir = head::lerp(ir, 0.4f, scalp);
            m = material(color, rough, ao, 1.0f, ir, 0.35f * (1.0f - scalp));
            // Facial hair grows on the chin, jaw and upper lip, not on the lips or above the cheeks.
            const float cheekLine = d.mouthY + 0.030f + 0.4f * std::max(0.0f, ax - 0.03f);
            const float belowCheeks = smoothstep(cheekLine, cheekLine - 0.012f, y);
            const float moustache = gauss2(x, dy - 0.012f, hw * 1.1f, 0.005f) * (y < sub - 0.002f ? 1.0f : 0.0f);
            const float beard =
                std::clamp(std::max(belowCheeks * smoothstep(-0.145f, -0.125f, y), moustache), 0.0f, 1.0f) *
                (1.0f - bare) * smoothstep(-0.01f, 0.02f, p.z) * (1.0f - scalp);
            m.rest.w = beard * a.facialHair;
            break;
        }
        case Part::MouthBag: {
            const float t = v.param.y;
            const float edge = std::min(t, 1.0f - t);
            glm::vec3 color = glm::mix(lip * 0.9f, gum, smoothstep(0.05f, 0.14f, edge));
            color = glm::mix(color, cavity, smoothstep(0.2f, 0.32f, edge));
            const float ao = head::lerp(0.85f, 0.12f, smoothstep(0.02f, 0.3f, edge));
            m = material(color, 0.35f, ao, 1.0f, 0.35f * ao, 0.2f);
            break;
        }
        case Part::UpperTeeth:
        case Part::LowerTeeth:
            m = material(teeth, 0.25f, std::max(0.35f, 0.92f - 14.0f * std::abs(p.x)), 1.8f, 0.85f, 0.1f);
            break;
        case Part::UpperGum:
        case Part::LowerGum:
            m = material(gum, 0.35f, std::max(0.3f, 0.75f - 12.0f * std::abs(p.x)), 1.2f, 0.5f, 0.2f);
            break;
        case Part::Tongue: {
            const float u = std::clamp(v.param.x, 0.0f, 1.0f);
            m = material(tongue, 0.42f, head::lerp(0.8f, 0.3f, u), 1.2f, 0.45f, 0.3f);
            break;
        }
        case Part::EyeSocket:
            m = material(toLinear({0.62f, 0.32f, 0.32f}), 0.3f, 0.25f, 1.0f, 0.3f, 0.0f);
            break;
        case Part::Ear: {
            const float cup = std::abs(p.x) < 0.97f * d.skullX + 0.002f ? 0.7f : 1.0f;
            m = material(skin * glm::vec3(1.03f, 0.94f, 0.92f), 0.5f, cup, 1.0f, 0.62f, 0.35f);
            break;
        }
        case Part::Eye: {
            const glm::vec3 centre(v.eye * d.eyeX, 0.0f, d.eyeZ);
            const glm::vec3 dir = glm::normalize(p - centre);
            const float theta = std::acos(std::clamp(dir.z, -1.0f, 1.0f));
            glm::vec3 color;
            float ir;
            if (theta < 0.115f) {
                color = glm::vec3(0.01f);
                ir = 0.03f;
            } else if (theta < 0.50f) {
                color = iris * (0.7f + 0.5f * (theta - 0.115f) / 0.385f);
                ir = 0.45f;
            } else if (theta < 0.56f) {
                color = iris * 0.35f;
                ir = 0.3f;
            } else {
                color = glm::mix(toLinear({0.93f, 0.91f, 0.89f}), toLinear({0.86f, 0.72f, 0.70f}),
                                 smoothstep(1.0f, 1.6f, theta));
                ir = 0.8f;
            }
            m = material(color, 0.06f, theta > 1.2f ? 0.7f : 1.0f, 2.0f, ir, 0.0f);
            break;
        }
        }
        m.rest = glm::vec4(p, m.rest.w);
        out[i] = m;
    }
    return out;
}

float uniform01(std::mt19937& rng) {
    return static_cast<float>(rng()) / 4294967296.0f;
}

} // namespace

Appearance Appearance::random(std::uint32_t seed) {
    std::mt19937 rng(seed);
    auto range = [&](float lo, float hi) { return lo + (hi - lo) * uniform01(rng); };
    Appearance a;
    a.skinTone = range(0.0f, 1.0f);
    a.lipColor = glm::vec3(range(0.62f, 0.80f), range(0.32f, 0.45f), range(0.34f, 0.45f));
    a.facialHair = uniform01(rng) < 0.5f ? 0.0f : range(0.15f, 0.9f);
    static const glm::vec3 kHair[] = {{0.05f, 0.04f, 0.03f}, {0.16f, 0.11f, 0.08f}, {0.35f, 0.24f, 0.15f},
                                      {0.62f, 0.48f, 0.30f}, {0.45f, 0.20f, 0.10f}, {0.55f, 0.55f, 0.55f}};
    static const glm::vec3 kIris[] = {{0.35f, 0.25f, 0.16f},
                                      {0.20f, 0.13f, 0.08f},
                                      {0.30f, 0.45f, 0.60f},
                                      {0.35f, 0.45f, 0.30f},
                                      {0.45f, 0.40f, 0.30f}};
    a.hairColor = kHair[rng() % std::size(kHair)];
    a.irisColor = kIris[rng() % std::size(kIris)];
    for (float* p : {&a.faceWidth, &a.faceLength, &a.jawWidth, &a.noseLength, &a.noseWidth, &a.mouthWidth,
                     &a.lipFullness, &a.eyeSpacing}) {
        *p = range(0.9f, 1.1f);
    }
    return a;
}

Result<void> validate(const Appearance& a) {
    auto check01 = [](float v, const char* name) -> Result<void> {
        if (!(v >= 0.0f && v <= 1.0f)) {
            return makeError(fmt::format("the appearance parameter {} is {}, but must be within [0, 1]", name, v));
        }
        return {};
    };
    VKFACE_TRY(check01(a.skinTone, "skinTone"));
    VKFACE_TRY(check01(a.facialHair, "facialHair"));
    for (const auto& [color, name] : {std::pair{a.lipColor, "lipColor"}, std::pair{a.hairColor, "hairColor"},
                                      std::pair{a.irisColor, "irisColor"}}) {
        for (int c = 0; c < 3; ++c) {
            VKFACE_TRY(check01(color[c], name));
        }
    }
    const std::pair<float, const char*> proportions[] = {{a.faceWidth, "faceWidth"},     {a.faceLength, "faceLength"},
                                                         {a.jawWidth, "jawWidth"},       {a.noseLength, "noseLength"},
                                                         {a.noseWidth, "noseWidth"},     {a.mouthWidth, "mouthWidth"},
                                                         {a.lipFullness, "lipFullness"}, {a.eyeSpacing, "eyeSpacing"}};
    for (const auto& [value, name] : proportions) {
        if (!(value >= 0.8f && value <= 1.2f)) {
            return makeError(fmt::format("the face proportion {} is {}, but must be within [0.8, 1.2] (1 is the "
                                         "average face)",
                                         name, value));
        }
    }
    return {};
}

Result<AvatarMesh> buildReferenceHead(const Appearance& appearance) {
    VKFACE_TRY(validate(appearance));
    const HeadModel model(appearance);
    AvatarMesh mesh;
    mesh.name = "reference head";
    mesh.positions = model.evaluate({});
    mesh.indices = model.indices();
    mesh.parts = model.parts();
    mesh.landmarks = model.landmarks();
    mesh.facialHairColor = toLinear(appearance.hairColor) * 0.6f;
    const std::size_t n = mesh.positions.size();

    for (std::size_t k = 0; k < rig::kShapeCount; ++k) {
        const std::vector<glm::vec3> shaped = model.evaluate(head::shapeControls(k));
        MorphTarget target;
        target.name = std::string(rig::shapes()[k].name);
        for (std::uint32_t v = 0; v < n; ++v) {
            const glm::vec3 delta = shaped[v] - mesh.positions[v];
            if (glm::length(delta) > kDeltaEpsilon) {
                target.positions.push_back({v, delta});
            }
        }
        mesh.targets.push_back(std::move(target));
    }
    mesh.defaultWeights.assign(mesh.targets.size(), 0.0f);

    // No seams to weld: give the adjacency normals that never match, then compute the real ones.
    mesh.normals.assign(n, glm::vec3(0.0f));
    mesh.materials.resize(n);
    mesh.normals = computeNormals(mesh.indices, mesh.positions, buildAdjacency(mesh));
    mesh.materials = materials(model, mesh.positions, appearance);
    VKFACE_TRY(validate(mesh));
    return mesh;
}

} // namespace vkface::renderer
