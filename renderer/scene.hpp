// What a frame shows: a camera preset, the rigid head pose, the headset's slippage and the lighting, turned
// into the uniforms of one frame (render_config.h).
//
// Camera presets, after the paper's prototype (Section 3):
//   front  a portrait of the avatar from 0.7 m, in a lit room
//   mouth  the headset's mouth camera: a PlayStation Eye with a 3.8 mm lens (6 µm pixels, 640×480, so
//          53.7°×41.5°), about 7 cm below and in front of the mouth, looking up at it, with two small LEDs
//          2.5 cm to each side of it pointed at the mouth
//   eye    the headset's infrared eye camera (FOVE): inside the headset, 3 cm from the eye, below it, lit by
//          infrared LEDs around the eye, 320×240 grayscale; room light barely reaches it
// The headset's cameras are fixed to the head, so a head rotation moves them with it and changes only how
// the room's light falls on the face; slippage moves them a little relative to the head.
#pragma once

#include "core/result.hpp"
#include "renderer/avatar_mesh.hpp"
#include "renderer/shaders/render_config.h"

#include <glm/gtc/quaternion.hpp>

#include <cstdint>
#include <string_view>

namespace vkface::renderer {

enum class ViewKind { Front, Mouth, Eye };
enum class EyeSide { Left, Right };

const char* viewKindName(ViewKind kind);
Result<ViewKind> parseViewKind(std::string_view name);

struct HeadPose {
    glm::quat rotation{1.0f, 0.0f, 0.0f, 0.0f}; // about Landmarks::pivot (w, x, y, z)
    glm::vec3 translation{0.0f};
};

// "w,x,y,z"; normalised. An Error for anything else, or a zero quaternion.
Result<glm::quat> parseQuaternion(std::string_view text);

// How the headset sits on the head this time: a small rigid offset of its cameras and LEDs, about a point
// between the eyes.
struct Slippage {
    glm::vec3 rotation{0.0f};    // axis × angle (radians), head frame
    glm::vec3 translation{0.0f}; // metres, head frame

    // Uniform within ±2.5° about each axis and ±3 mm along each, times `scale`; the same seed gives the same
    // offset on every machine.
    static Slippage random(std::uint32_t seed, float scale = 1.0f);
};

struct Lighting {
    float room = 1.0f; // 1: a bright office; 0: complete darkness, the headset's LEDs only
    float leds = 1.0f; // the LEDs' intensity (1 as built; 0 off)
};

// Where the eyes look, in the head's frame, radians: yaw towards the head's left (+X), pitch up; 0 straight
// ahead. Both eyeballs turn alike about their centres (parts with MeshPart::eyeball; an avatar without such
// parts looks ahead whatever the gaze). kMaxGazeRadians bounds both: the eye's own range of motion.
struct Gaze {
    float yaw = 0.0f;
    float pitch = 0.0f;
};
inline constexpr float kMaxGazeRadians = 0.7f; // about 40 degrees
// The eyeball's turn for `gaze`, about `centre`: avatar → avatar.
glm::mat4 eyeballTurn(const Gaze& gaze, const glm::vec3& centre);

struct ViewSpec {
    ViewKind kind = ViewKind::Front;
    EyeSide eye = EyeSide::Left; // which eye the eye camera watches
    HeadPose pose;
    Slippage slippage;
    Lighting lighting;
    bool facialHair = true; // draw the avatar's facial hair (its density is part of the avatar)
    Gaze gaze;
};

struct ViewDefaults {
    std::uint32_t width = 640;
    std::uint32_t height = 480;
    bool infrared = false; // grayscale output
};
ViewDefaults viewDefaults(ViewKind kind);

struct FrameSetup {
    shaders::FrameUniforms uniforms{};
    glm::vec3 clearColor{0.0f}; // linear
    bool infrared = false;
};

// The uniforms for `view` of an avatar with `landmarks`, at `width`×`height`.
FrameSetup frameSetup(const ViewSpec& view, const AvatarMesh& avatar, std::uint32_t width, std::uint32_t height);

} // namespace vkface::renderer
