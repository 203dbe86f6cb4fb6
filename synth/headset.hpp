// The headset's cameras looking at a synthetic subject: the mouth and eye frames of one instant of a
// performance rendered as the cameras see them (the subject's appearance, the session's slippage drifting
// over time, its lighting, exposure and sensor noise), on the application's device. Used by the dataset
// writer, by sessions in the recording format, and by `vkface run`'s embedded default.
//
// Each camera can be rendered at any size and with its field of view widened by a margin (`fieldScale`):
// datasets render the camera directly at the small size the networks' preprocessing reads, plus a margin for
// augmentation, rather than rendering 640x480 and shrinking it. Sensor noise is given per pixel of the real
// camera and scaled to the rendered pixel (a rendered pixel averages many sensor pixels, so its noise is
// smaller by the square root of their count), so the networks see the same noise at every size.
//
// Deterministic: the same identity, conditions, instant, frame index and options give the same bytes. The
// noise comes from a hash of (identity seed, session, camera, frame index, pixel), not std:: distributions.
// One thread at a time.
#pragma once

#include "engine/device.hpp"
#include "renderer/image_io.hpp"
#include "renderer/scene.hpp"
#include "synth/performance.hpp"

#include <cstdint>
#include <memory>

namespace vkface::synth {

enum class Camera { Mouth, Eye };
const char* cameraName(Camera camera); // "mouth", "eye"

struct CameraSize {
    std::uint32_t width = 0;
    std::uint32_t height = 0;
    float fieldScale = 1.0f; // the rendered field of view over the camera's own (1: exactly what it sees)
};

struct HeadsetOptions {
    // The cameras' own by default: 640x480 RGB at 30 fps, 320x240 IR gray at 60 fps.
    CameraSize mouth{640, 480, 1.0f};
    CameraSize eye{320, 240, 1.0f};
    renderer::EyeSide eyeSide = renderer::EyeSide::Left; // the eye the eye camera watches
    std::uint32_t session = 0;                           // seeds the noise with the identity's seed
};

// The real cameras' sizes and rates.
constexpr std::uint32_t kMouthCameraWidth = 640, kMouthCameraHeight = 480;
constexpr std::uint32_t kEyeCameraWidth = 320, kEyeCameraHeight = 240;
constexpr double kMouthFps = 30, kEyeFps = 60;

// What the cameras see at one instant.
struct Moment {
    Weights weights{};                      // rig order
    float neutral = 0;                      // the label: 1 neutral, 0 expressive (not drawn)
    glm::quat head{1.0f, 0.0f, 0.0f, 0.0f}; // the head's rotation
    renderer::Gaze gaze;                    // where the eyes look (not a rig weight: synth/gaze.hpp)
    double progress = 0;                    // through the session, 0 … 1: how far the slippage has drifted
};

// The slippage at `progress` through a session: from conditions.slippage, drifting smoothly (ease in and
// out) to conditions.slippage + slippageDrift at the end.
renderer::Slippage slippageAt(const SessionConditions& conditions, double progress);

class SyntheticHeadset {
public:
    static Result<std::unique_ptr<SyntheticHeadset>> create(DeviceContext& device, const Identity& identity,
                                                            const SessionConditions& conditions,
                                                            const HeadsetOptions& options = {});
    virtual ~SyntheticHeadset() = default;

    // A camera's frame (mouth RGB, eye gray) of `moment`. `frameIndex` (that camera's frame counter) seeds
    // its sensor noise.
    virtual Result<renderer::Image> frame(Camera camera, const Moment& moment, std::uint64_t frameIndex) = 0;
    virtual const HeadsetOptions& options() const = 0;
};

} // namespace vkface::synth
