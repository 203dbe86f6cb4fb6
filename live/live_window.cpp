#include "live/live_window.hpp"

#include <GLFW/glfw3.h>
#include <fmt/format.h>

#include <algorithm>

namespace vkface::live {

namespace {

constexpr std::array<int, 8> kKeys = {GLFW_KEY_UP, GLFW_KEY_DOWN, GLFW_KEY_RIGHT, GLFW_KEY_LEFT,
                                      GLFW_KEY_S,  GLFW_KEY_C,    GLFW_KEY_Q,     GLFW_KEY_ESCAPE};

} // namespace

Result<std::unique_ptr<LiveWindow>> LiveWindow::open(std::uint32_t width, std::uint32_t height) {
    std::unique_ptr<LiveWindow> w(new LiveWindow);
    VKFACE_ASSIGN(w->window_, renderer::Window::open("vkface run", width, height));
    return w;
}

LiveWindow::~LiveWindow() {
    detach();
}

Result<void> LiveWindow::attach(DeviceContext& device, const renderer::GpuAvatar& avatar) {
    detach();
    VKFACE_ASSIGN(renderer::Presenter p, renderer::Presenter::create(device, window_, avatar));
    presenter_.emplace(std::move(p));
    return {};
}

void LiveWindow::detach() {
    presenter_.reset();
}

Result<void> LiveWindow::draw(const renderer::AvatarMesh& mesh, renderer::ViewKind view, const glm::quat& head,
                              renderer::WeightSource device, std::span<const float> host) {
    VKFACE_CHECK(presenter_);
    const VkExtent2D e = presenter_->extent();
    if (e.width == 0 || e.height == 0) {
        return {}; // minimised
    }
    renderer::ViewSpec spec;
    spec.kind = view;
    spec.pose.rotation = head;
    const renderer::FrameSetup setup = renderer::frameSetup(spec, mesh, e.width, e.height);
    return host.empty() ? presenter_->drawFrame(setup, device) : presenter_->drawFrame(setup, host);
}

std::uint64_t LiveWindow::framesPresented() const {
    return presenter_ ? presenter_->framesPresented() : 0;
}

bool LiveWindow::poll(Controls& controls, const std::function<void(const std::string&)>& say) {
    window_.pollEvents();
    std::array<bool, kKeys.size()> pressed{};
    for (std::size_t i = 0; i < kKeys.size(); ++i) {
        const bool down = glfwGetKey(window_.handle(), kKeys[i]) == GLFW_PRESS;
        pressed[i] = down && !down_[i];
        down_[i] = down;
    }
    ops::GateControls gate = controls.gate();
    const ops::GateControls before = gate;
    if (pressed[0]) {
        gate.alpha += 0.25f;
    }
    if (pressed[1]) {
        gate.alpha = std::max(0.25f, gate.alpha - 0.25f);
    }
    if (pressed[2]) {
        gate.beta += 0.5f;
    }
    if (pressed[3]) {
        gate.beta -= 0.5f;
    }
    if (gate.alpha != before.alpha || gate.beta != before.beta) {
        controls.setGate(gate);
        say(fmt::format("gate: alpha {:.2f}, beta {:.2f}", gate.alpha, gate.beta));
    }
    if (pressed[4]) {
        controls.setSmoothing(!controls.smoothing());
        say(fmt::format("smoothing {}", controls.smoothing() ? "on" : "off"));
    }
    if (pressed[5]) {
        controls.requestRecenter();
        say("head recentered");
    }
    if (pressed[6] || pressed[7]) {
        window_.requestClose();
    }
    return !window_.shouldClose();
}

} // namespace vkface::live
