// `vkface run --window`: the avatar in a desktop window, drawn from the model's weight buffer in place (or
// the host's shaped copy), with the controls on the keyboard:
//
//   Up / Down      the gate's alpha, up or down by 0.25 (at least 0.25)
//   Right / Left   the gate's beta, up or down by 0.5
//   S              smoothing on or off
//   C              recenter the head
//   Q, Escape      stop the run (as closing the window does)
//
// The window outlives a device loss (the presenter is made again on the new device). GLFW wants it used
// from one thread: the pipeline's.
#pragma once

#include "live/controls.hpp"
#include "renderer/avatar_mesh.hpp"
#include "renderer/gpu_avatar.hpp"
#include "renderer/scene.hpp"
#include "renderer/window.hpp"

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>

namespace vkface::live {

class LiveWindow {
public:
    static Result<std::unique_ptr<LiveWindow>> open(std::uint32_t width, std::uint32_t height);
    ~LiveWindow();

    std::vector<std::string> instanceExtensions() const { return window_.instanceExtensions(); }
    // The swapchain on `device` for `avatar`; detach() before either goes.
    Result<void> attach(DeviceContext& device, const renderer::GpuAvatar& avatar);
    void detach();

    // Draws a frame with the weights in `device` or, when given, `host`.
    Result<void> draw(const renderer::AvatarMesh& mesh, renderer::ViewKind view, const glm::quat& head,
                      renderer::WeightSource device, std::span<const float> host);
    // Handles the window's events and keys; what changed is said through `say`. False once the user closed
    // the window or pressed Q or Escape.
    bool poll(Controls& controls, const std::function<void(const std::string&)>& say);
    std::uint64_t framesPresented() const;

private:
    LiveWindow() = default;
    renderer::Window window_;
    std::optional<renderer::Presenter> presenter_;
    std::array<bool, 8> down_{}; // keys held at the last poll, for edge detection
};

} // namespace vkface::live
