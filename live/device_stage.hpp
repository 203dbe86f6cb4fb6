// What `vkface run` keeps on the device: the face model and the avatar's renderer, made together on one
// device context so that the renderer reads the model's weight buffer in place. Made again, on lavapipe,
// when the device is lost. The model is made at the first frame, when the cameras' frame layouts are known.
//
// The eye's step has a submission path of its own (PipelineOptions::eyeApart): the eye camera's 60 fps period
// (16.7 ms) is shorter than one render submission on lavapipe (15 - 35 ms), and on one queue an eye step waits
// behind the render it arrived during. So the stage opens a second path onto the same physical device
// (DeviceContext::openSecondPath): a second queue where the device has one (GPUs), else a second VkDevice
// (lavapipe, whose single queue per device runs on a thread of its own: the two devices run in parallel). The
// eye's network there writes its own 7 weights; they reach the renderer's weight buffer through the host at
// the next mouth step (face_model.hpp, "The eye apart"). The mouth, whose weights the renderer reads in place,
// stays on the first device. When the second path cannot be opened, the eye shares the first queue, as it does
// when the option is off, and eyePath() says which.
#pragma once

#include "face/face_model.hpp"
#include "live/device_fallback.hpp"
#include "live/live_window.hpp"
#include "live/pipeline.hpp"
#include "renderer/avatar.hpp"
#include "renderer/gpu_avatar.hpp"
#include "renderer/offscreen.hpp"

#include <memory>
#include <optional>

namespace vkface::live {

class DeviceStage {
public:
    // Opens the device (with the fallback), the avatar on it when given, the offscreen renderer when there is
    // a video, and the window's swapchain when there is a window.
    static Result<std::unique_ptr<DeviceStage>> create(const DeviceOptions& device, const PipelineOptions& options,
                                                       const renderer::Avatar* avatar, LiveWindow* window);
    ~DeviceStage();

    // Makes the model for frames of these layouts, unless it exists.
    Result<void> ensureModel(const capture::Frame& mouth, const capture::Frame& eye);
    Result<void> ensureModel(const ops::FrameLayout& mouth, const ops::FrameLayout& eye);
    // Whether a frame of this shape fits the model made.
    bool fitsMouth(const capture::Frame& mouth) const;
    bool fitsEye(const capture::Frame& eye) const;
    // The layouts the model was made for, if it was.
    struct Layouts {
        ops::FrameLayout mouth, eye;
    };
    std::optional<Layouts> layouts() const;

    face::FaceModel& model() { return *model_; }
    bool rendering() const { return renderer_.has_value(); }
    // Renders the avatar with the model's latest weights in place, or with `hostWeights` when given. The render
    // and show calls may run on another thread than the model's steps (one thread for both).
    Result<renderer::Image> render(const glm::quat& head, const RigWeights* hostWeights);
    bool showing() const { return window_ != nullptr; }
    // Draws the window's frame likewise.
    Result<void> show(const glm::quat& head, const RigWeights* hostWeights);

    DeviceContext& device() { return *opened_.device; }
    // Whether the eye's step runs on a submission path of its own, and in words where it runs.
    bool eyeApart() const { return eyeDevice_ != nullptr; }
    const std::string& eyePath() const { return eyePath_; }
    const std::optional<std::string>& fallback() const { return opened_.fallback; }

private:
    DeviceStage() = default;
    static bool sameLayout(const ops::FrameLayout& layout, const capture::Frame& frame);

    OpenedDevice opened_;                      // first: destroyed last
    std::unique_ptr<DeviceContext> eyeDevice_; // the eye's second path, when it has one; after the model
    std::string eyePath_;
    const PipelineOptions* options_ = nullptr;
    const renderer::Avatar* avatar_ = nullptr;
    LiveWindow* window_ = nullptr;
    std::optional<renderer::GpuAvatar> gpu_;
    std::optional<renderer::OffscreenRenderer> renderer_;
    std::unique_ptr<face::FaceModel> model_;
    ops::FrameLayout mouthLayout_, eyeLayout_;
    std::uint64_t gateVersion_ = ~std::uint64_t(0);

    friend Result<void> applyGate(DeviceStage& stage, const Controls& controls);
};

// Applies the controls' gate to the model when it changed since the last call.
Result<void> applyGate(DeviceStage& stage, const Controls& controls);

} // namespace vkface::live
