// A desktop window (GLFW, on X11 or Wayland) and the swapchain that shows a GpuAvatar in it.
//
//   auto window = Window::open("vkface", 640, 480);          // before the device: it names the extensions
//   options.instanceExtensions = window->instanceExtensions();
//   options.deviceExtensions = {VK_KHR_SWAPCHAIN_EXTENSION_NAME};
//   auto device = DeviceContext::create(options);
//   auto presenter = Presenter::create(*device, *window, avatar);
//   while (!window->shouldClose()) { window->pollEvents(); presenter->drawFrame(setup, weights); }
//
// The presenter owns the window's surface and swapchain and recreates the swapchain when the window is
// resized (or the surface says it is out of date); a minimised window draws nothing until it is restored.
// Two frames are in flight. Destroy the presenter before the device, and the window after the presenter.
// GLFW wants its windows used from the main thread only.
#pragma once

#include "engine/device.hpp"
#include "engine/recorder.hpp"
#include "renderer/device_image.hpp"
#include "renderer/gpu_avatar.hpp"
#include "renderer/mesh_pipeline.hpp"
#include "renderer/scene.hpp"

#include <array>
#include <memory>
#include <span>
#include <string>
#include <vector>

struct GLFWwindow;

namespace vkface::renderer {

class Window {
public:
    // An Error with advice when there is no display (no X server or Wayland compositor) or no Vulkan support.
    static Result<Window> open(const std::string& title, std::uint32_t width, std::uint32_t height);

    Window() = default;
    Window(Window&& other) noexcept;
    Window& operator=(Window&& other) noexcept;
    Window(const Window&) = delete;
    Window& operator=(const Window&) = delete;
    ~Window();

    // The instance extensions a device needs to present to this window.
    std::vector<std::string> instanceExtensions() const;

    bool shouldClose() const;
    void requestClose();
    void pollEvents();
    // Sleeps until an event arrives or `seconds` pass (for a minimised window).
    void waitEvents(double seconds);
    void setSize(std::uint32_t width, std::uint32_t height);
    VkExtent2D framebufferSize() const;
    // True once after each resize of the framebuffer.
    bool takeResized();
    GLFWwindow* handle() const { return window_; }

private:
    GLFWwindow* window_ = nullptr;
    std::unique_ptr<bool> resized_; // where GLFW's callback writes; stable across moves
};

class Presenter {
public:
    static Result<Presenter> create(DeviceContext& device, Window& window, const GpuAvatar& avatar);

    Presenter();
    Presenter(Presenter&&) noexcept;
    Presenter& operator=(Presenter&&) noexcept;
    ~Presenter();

    // Draws and presents one frame with rig (input) weights from the host, or read from a device buffer.
    // `setup` is for the current extent() (after a resize the first frame may still use the old one).
    // Returns without drawing while the window is minimised.
    Result<void> drawFrame(const FrameSetup& setup, std::span<const float> weights);
    Result<void> drawFrame(const FrameSetup& setup, WeightSource weights);

    VkExtent2D extent() const;
    std::uint64_t framesPresented() const;
    std::uint32_t swapchainsCreated() const;

private:
    struct State;
    std::unique_ptr<State> state_;
};

} // namespace vkface::renderer
