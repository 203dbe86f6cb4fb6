// vkface view: shows an avatar in a window, animated by a CSV of rig weights (looped at its frame rate) or,
// without one, by a tour of the rig's shapes, each rising and falling in turn.
#include "tools/commands.hpp"
#include "tools/options.hpp"

#include "renderer/avatar.hpp"
#include "renderer/gpu_avatar.hpp"
#include "renderer/weight_csv.hpp"
#include "renderer/window.hpp"
#include "rig/rig.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>

namespace vkface::tools {

namespace {

using namespace vkface::renderer;
using Clock = std::chrono::steady_clock;

struct ViewOptions {
    std::string avatar = "reference";
    std::string mapping;
    int appearanceSeed = -1;
    std::string weights;
    std::string view = "front";
    int width = 800, height = 600;
    double fps = 30.0;
    int frames = 0; // 0: until the window is closed
};

// The tour: shape k rises and falls over one second, then the next.
std::vector<float> tourWeights(double seconds) {
    std::vector<float> w(rig::kShapeCount, 0.0f);
    const double phase = std::fmod(seconds, double(rig::kShapeCount));
    const std::size_t k = static_cast<std::size_t>(phase);
    w[k] = static_cast<float>(std::sin((phase - double(k)) * 3.14159265358979));
    return w;
}

Result<void> runView(const ViewOptions& o, const GlobalOptions& global) {
    AvatarOptions avatarOptions;
    avatarOptions.mappingFile = o.mapping;
    if (o.appearanceSeed >= 0) {
        avatarOptions.appearance = Appearance::random(static_cast<std::uint32_t>(o.appearanceSeed));
    }
    VKFACE_ASSIGN(Avatar avatar, loadAvatar(o.avatar, avatarOptions));
    for (const std::string& w : avatar.warnings) {
        fmt::print(stderr, "vkface: warning: {}\n", w);
    }
    if (!avatar.rig.report.missingWarning().empty()) {
        fmt::print(stderr, "vkface: warning: {}\n", avatar.rig.report.missingWarning());
    }
    std::vector<WeightFrame> track;
    if (!o.weights.empty()) {
        VKFACE_ASSIGN(track, readWeightCsv(o.weights));
        if (track.empty()) {
            return makeError(fmt::format("{} has no frames", o.weights));
        }
    }
    ViewSpec view;
    VKFACE_ASSIGN(view.kind, parseViewKind(o.view));

    VKFACE_ASSIGN(Window window,
                  Window::open("vkface: " + avatar.mesh.name, std::uint32_t(o.width), std::uint32_t(o.height)));
    DeviceOptions deviceOptions;
    deviceOptions.instanceExtensions = window.instanceExtensions();
    deviceOptions.deviceExtensions = {VK_KHR_SWAPCHAIN_EXTENSION_NAME};
    std::unique_ptr<DeviceContext> device = openDevice(global, deviceOptions);
    if (!device) {
        return makeError("no Vulkan device that can show a window");
    }
    fmt::print("device: {}\n", device->describe());
    VKFACE_ASSIGN(GpuAvatar gpu, GpuAvatar::create(*device, avatar.mesh, avatar.rig.matrix));
    VKFACE_ASSIGN(Presenter presenter, Presenter::create(*device, window, gpu));

    const auto start = Clock::now();
    auto lastReport = start;
    std::uint64_t reported = 0;
    while (!window.shouldClose()) {
        window.pollEvents();
        if (window.framebufferSize().width == 0 || window.framebufferSize().height == 0) {
            window.waitEvents(0.1); // minimised: nothing to draw
            continue;
        }
        const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
        const std::vector<float> weights =
            track.empty() ? tourWeights(seconds)
                          : track[static_cast<std::size_t>(seconds * o.fps) % track.size()].weights;
        const VkExtent2D extent = presenter.extent();
        VKFACE_TRY(presenter.drawFrame(
            frameSetup(view, avatar.mesh, std::max(extent.width, 1u), std::max(extent.height, 1u)), weights));
        const auto now = Clock::now();
        if (now - lastReport > std::chrono::seconds(2)) {
            const double span = std::chrono::duration<double>(now - lastReport).count();
            fmt::print("{:.1f} fps at {}×{}\n", double(presenter.framesPresented() - reported) / span, extent.width,
                       extent.height);
            lastReport = now;
            reported = presenter.framesPresented();
        }
        if (o.frames > 0 && presenter.framesPresented() >= std::uint64_t(o.frames)) {
            window.requestClose();
        }
    }
    return {};
}

void setupView(CLI::App& cmd, GlobalOptions& global) {
    static ViewOptions o;
    cmd.description("Show an avatar in a window, animated by rig weights or by a tour of the rig's shapes");
    cmd.add_option("--avatar", o.avatar, "'reference' (the procedural head) or a .gltf/.glb file")
        ->capture_default_str();
    cmd.add_option("--mapping", o.mapping, "JSON file mapping a glTF avatar's target names to rig shapes");
    cmd.add_option("--appearance-seed", o.appearanceSeed, "random appearance of the reference head (seed)")
        ->check(countIn(-1, 2147483647));
    cmd.add_option("--weights", o.weights, "CSV of rig weights (frame,time,<shapes...>,neutral), looped");
    cmd.add_option("--fps", o.fps, "frame rate of the CSV")->capture_default_str()->check(finiteIn(1, 1000));
    cmd.add_option("--view", o.view, "front, mouth or eye")->capture_default_str();
    cmd.add_option("--width", o.width, "window width")->capture_default_str()->check(countIn(1, 8192));
    cmd.add_option("--height", o.height, "window height")->capture_default_str()->check(countIn(1, 8192));
    cmd.add_option("--frames", o.frames, "close after this many frames (0: when the window is closed)")
        ->check(countIn(0, 1'000'000'000));
    cmd.callback([&global] {
        if (Result<void> r = runView(o, global); !r) {
            fail(r.error().message);
        }
    });
}

} // namespace

VKFACE_COMMAND(view, setupView);

} // namespace vkface::tools
