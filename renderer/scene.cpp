#include "renderer/scene.hpp"

#include <fmt/format.h>
#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <random>

namespace vkface::renderer {

namespace {

// The mouth camera: 3.8 mm focal length over a 3.84 × 2.88 mm sensor (640 × 480 pixels of 6 µm).
constexpr float kMouthFocalMm = 3.8f;
constexpr float kMouthSensorHeightMm = 2.88f;
constexpr float kEyeFovDegrees = 62.0f;
constexpr float kFrontFovDegrees = 25.0f;

struct Camera {
    glm::vec3 position;
    glm::vec3 target;
    glm::vec3 up;
    float fovY;
    float nearPlane;
    float farPlane;
};

glm::mat4 slippageMatrix(const Slippage& s, const glm::vec3& centre) {
    glm::mat4 m = glm::translate(glm::mat4(1.0f), centre + s.translation);
    const float angle = glm::length(s.rotation);
    if (angle > 0.0f) {
        m = glm::rotate(m, angle, s.rotation / angle);
    }
    return glm::translate(m, -centre);
}

glm::vec3 transformPoint(const glm::mat4& m, const glm::vec3& p) {
    return glm::vec3(m * glm::vec4(p, 1.0f));
}
glm::vec3 transformVector(const glm::mat4& m, const glm::vec3& v) {
    return glm::vec3(m * glm::vec4(v, 0.0f));
}

// Lights go in order of importance: the first VKFACE_SPECULAR_LIGHTS also give highlights.
void addLight(shaders::FrameUniforms& u, const glm::vec4& position, const glm::vec3& color) {
    const int count = static_cast<int>(u.settings.z);
    if (count >= VKFACE_MAX_LIGHTS || color == glm::vec3(0.0f)) {
        return;
    }
    u.lights[count].position = position;
    u.lights[count].color = glm::vec4(color, 0.0f);
    u.settings.z = static_cast<float>(count + 1);
    u.settings.w = static_cast<float>(std::min(count + 1, VKFACE_SPECULAR_LIGHTS));
}

// The room: a warm key light from the upper left of the front camera, a cool fill, a rim light from behind,
// and sky and floor bounce. `scale` is how much of it reaches the face.
void addRoom(shaders::FrameUniforms& u, float scale) {
    if (scale <= 0.0f) {
        return;
    }
    addLight(u, glm::vec4(glm::normalize(glm::vec3(-0.5f, 0.6f, 0.8f)), 0.0f),
             scale * 2.6f * glm::vec3(1.0f, 0.95f, 0.88f));
    addLight(u, glm::vec4(glm::normalize(glm::vec3(0.8f, 0.1f, 0.6f)), 0.0f),
             scale * 0.8f * glm::vec3(0.85f, 0.92f, 1.0f));
    addLight(u, glm::vec4(glm::normalize(glm::vec3(0.2f, 0.5f, -1.0f)), 0.0f), scale * 0.7f * glm::vec3(1.0f));
    u.ambientSky = glm::vec4(scale * 0.55f * glm::vec3(0.9f, 0.95f, 1.0f), 0.0f);
    u.ambientGround = glm::vec4(scale * 0.2f * glm::vec3(0.8f, 0.75f, 0.7f), 0.0f);
}

} // namespace

const char* viewKindName(ViewKind kind) {
    switch (kind) {
    case ViewKind::Front:
        return "front";
    case ViewKind::Mouth:
        return "mouth";
    case ViewKind::Eye:
        return "eye";
    }
    return "?";
}

Result<ViewKind> parseViewKind(std::string_view name) {
    for (ViewKind k : {ViewKind::Front, ViewKind::Mouth, ViewKind::Eye}) {
        if (name == viewKindName(k)) {
            return k;
        }
    }
    return makeError(fmt::format("unknown view '{}' (expected front, mouth or eye)", name));
}

Result<glm::quat> parseQuaternion(std::string_view text) {
    float values[4];
    std::size_t pos = 0;
    for (int i = 0; i < 4; ++i) {
        const std::size_t end = i < 3 ? text.find(',', pos) : text.size();
        if (end == std::string_view::npos) {
            return makeError(fmt::format("'{}' is not a quaternion: expected four numbers w,x,y,z", text));
        }
        const std::string part(text.substr(pos, end - pos));
        char* stop = nullptr;
        values[i] = std::strtof(part.c_str(), &stop);
        if (part.empty() || stop != part.c_str() + part.size() || !std::isfinite(values[i])) {
            return makeError(
                fmt::format("'{}' is not a quaternion: '{}' is not a number (expected w,x,y,z)", text, part));
        }
        pos = end + 1;
    }
    const glm::quat q(values[0], values[1], values[2], values[3]);
    const float len = glm::length(q);
    if (!(len > 1e-6f)) {
        return makeError(fmt::format("'{}' is not a rotation: the quaternion has length 0", text));
    }
    return q / len;
}

Slippage Slippage::random(std::uint32_t seed, float scale) {
    // A fixed generator and a fixed conversion to [−1, 1), so the offset is the same everywhere.
    std::mt19937 rng(seed);
    auto uniform = [&] { return static_cast<float>(rng()) / 2147483648.0f - 1.0f; };
    Slippage s;
    const float maxAngle = glm::radians(2.5f) * scale;
    const float maxShift = 0.003f * scale;
    s.rotation = glm::vec3(uniform(), uniform(), uniform()) * maxAngle;
    s.translation = glm::vec3(uniform(), uniform(), uniform()) * maxShift;
    return s;
}

ViewDefaults viewDefaults(ViewKind kind) {
    switch (kind) {
    case ViewKind::Front:
        return {640, 480, false};
    case ViewKind::Mouth:
        return {640, 480, false};
    case ViewKind::Eye:
        return {320, 240, true};
    }
    return {};
}

glm::mat4 eyeballTurn(const Gaze& gaze, const glm::vec3& centre) {
    const float yaw = std::clamp(gaze.yaw, -kMaxGazeRadians, kMaxGazeRadians);
    const float pitch = std::clamp(gaze.pitch, -kMaxGazeRadians, kMaxGazeRadians);
    // The eye looks along +Z: a yaw about +Y turns it towards +X, a pitch about −X turns it up.
    const glm::mat4 turn = glm::rotate(glm::mat4(1.0f), yaw, glm::vec3(0.0f, 1.0f, 0.0f)) *
                           glm::rotate(glm::mat4(1.0f), -pitch, glm::vec3(1.0f, 0.0f, 0.0f));
    return glm::translate(glm::mat4(1.0f), centre) * turn * glm::translate(glm::mat4(1.0f), -centre);
}

FrameSetup frameSetup(const ViewSpec& view, const AvatarMesh& avatar, std::uint32_t width, std::uint32_t height) {
    VKFACE_CHECK(width > 0 && height > 0);
    const Landmarks& lm = avatar.landmarks;
    FrameSetup out;
    shaders::FrameUniforms& u = out.uniforms;

    glm::mat4 model = glm::translate(glm::mat4(1.0f), view.pose.translation + lm.pivot);
    model = model * glm::mat4_cast(glm::normalize(view.pose.rotation));
    model = glm::translate(model, -lm.pivot);
    u.model = model;
    u.eyeballs[0] = eyeballTurn(view.gaze, lm.leftEyeball);
    u.eyeballs[1] = eyeballTurn(view.gaze, lm.rightEyeball);

    const glm::vec3 eyesMid = 0.5f * (lm.leftEye + lm.rightEye);
    const glm::vec3 hmdCentre = eyesMid + glm::vec3(0.0f, 0.0f, 0.03f);
    // Head frame → world for everything fixed to the headset.
    const glm::mat4 hmd = model * slippageMatrix(view.slippage, hmdCentre);
    const float leds = view.lighting.leds;
    const float room = std::clamp(view.lighting.room, 0.0f, 1.0f);

    Camera cam{};
    switch (view.kind) {
    case ViewKind::Front: {
        const glm::vec3 centre = glm::vec3(0.5f * (eyesMid.x + lm.mouth.x), 0.45f * eyesMid.y + 0.55f * lm.mouth.y,
                                           std::max(eyesMid.z, lm.mouth.z));
        const float fov = glm::radians(kFrontFovDegrees);
        const float distance = (lm.headHeight / 0.85f) * 0.5f / std::tan(fov * 0.5f);
        cam = {centre + glm::vec3(0.0f, 0.0f, distance),
               centre,
               {0.0f, 1.0f, 0.0f},
               fov,
               0.05f * distance,
               3.0f * distance};
        addRoom(u, room);
        // Only the key light's highlight is worth its cost at this distance.
        u.settings.w = std::min(u.settings.w, 1.0f);
        out.clearColor = glm::vec3(0.02f, 0.025f, 0.03f) + room * glm::vec3(0.06f, 0.07f, 0.08f);
        break;
    }
    case ViewKind::Mouth: {
        const glm::vec3 position = lm.mouth + glm::vec3(0.0f, -0.022f, 0.066f);
        const glm::vec3 target = lm.mouth + glm::vec3(0.0f, -0.008f, 0.0f);
        const float fov = 2.0f * std::atan(0.5f * kMouthSensorHeightMm / kMouthFocalMm);
        cam = {transformPoint(hmd, position),
               transformPoint(hmd, target),
               transformVector(hmd, {0.0f, 1.0f, 0.0f}),
               fov,
               0.005f,
               2.0f};
        const glm::vec3 ledColor = leds * 0.012f * glm::vec3(1.0f, 0.97f, 0.92f);
        for (float side : {-1.0f, 1.0f}) {
            addLight(u, glm::vec4(transformPoint(hmd, position + glm::vec3(side * 0.025f, 0.0f, 0.0f)), 1.0f),
                     ledColor);
        }
        // The headset shades the lower face a little from the room.
        addRoom(u, 0.7f * room);
        out.clearColor = room * glm::vec3(0.12f, 0.12f, 0.13f);
        break;
    }
    case ViewKind::Eye: {
        const glm::vec3 eye = view.eye == EyeSide::Left ? lm.leftEye : lm.rightEye;
        const glm::vec3 position = eye + glm::vec3(0.0f, -0.016f, 0.027f);
        const glm::vec3 target = eye + glm::vec3(0.0f, 0.005f, 0.0f);
        cam = {transformPoint(hmd, position),
               transformPoint(hmd, target),
               transformVector(hmd, {0.0f, 1.0f, 0.0f}),
               glm::radians(kEyeFovDegrees),
               0.004f,
               1.0f};
        const glm::vec3 ledColor = leds * 0.0015f * glm::vec3(1.0f);
        for (int i = 0; i < 4; ++i) {
            const float a = glm::radians(45.0f + 90.0f * static_cast<float>(i));
            const glm::vec3 p = eye + glm::vec3(0.022f * std::cos(a), 0.018f * std::sin(a), 0.026f);
            addLight(u, glm::vec4(transformPoint(hmd, p), 1.0f), ledColor);
        }
        // Inside the headset only a little room light leaks in.
        addRoom(u, 0.03f * room);
        out.clearColor = glm::vec3(0.0f);
        out.infrared = true;
        break;
    }
    }

    glm::mat4 proj = glm::perspectiveRH_ZO(cam.fovY, float(width) / float(height), cam.nearPlane, cam.farPlane);
    proj[1][1] *= -1.0f; // Vulkan's clip space has y pointing down
    u.viewProj = proj * glm::lookAtRH(cam.position, cam.target, cam.up);
    u.cameraPosition = glm::vec4(cam.position, 1.0f);
    u.hair = glm::vec4(avatar.facialHairColor, view.facialHair ? 1.0f : 0.0f);
    u.settings.x = 1.0f;
    u.settings.y = out.infrared ? 1.0f : 0.0f;
    return out;
}

} // namespace vkface::renderer
