// vkface view: shows an avatar in a window, animated by a CSV of rig weights (looped at its frame rate), by
// the raw weights stream of `vkface run` on this or another machine (--listen, stream/raw_udp.hpp) or,
// without either, by a tour of the rig's shapes, each rising and falling in turn. With --listen and
// --no-window it renders each newest packet offscreen instead (for machines and tests without a display).
#include "tools/commands.hpp"
#include "tools/options.hpp"

#include "renderer/avatar.hpp"
#include "renderer/gpu_avatar.hpp"
#include "renderer/offscreen.hpp"
#include "renderer/window.hpp"
#include "rig/labels.hpp"
#include "rig/rig.hpp"
#include "stream/raw_udp.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <optional>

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
    int frames = 0;     // 0: until the window is closed
    std::string listen; // [ADDR:]PORT of the raw weights stream; empty: not listening
    bool noWindow = false;
    std::string out; // with --no-window: the last frame as a PNG
};

volatile std::sig_atomic_t gStop = 0;
void requestStop(int) {
    gStop = 1;
}

// The raw stream's listener and the newest weights it accepted (none yet: the neutral face).
struct Listening {
    stream::RawUdpListener listener;
    std::vector<float> weights = std::vector<float>(rig::kShapeCount, 0.0f);
    std::optional<stream::RawFrame> last;

    bool update(std::chrono::milliseconds wait) {
        std::optional<stream::RawFrame> f = wait.count() > 0 ? listener.wait(wait) : listener.poll();
        if (f) {
            weights.assign(f->weights.begin(), f->weights.end());
            last = f;
        }
        return f.has_value();
    }
    void printSummary() const {
        fmt::print("raw stream on {}: {}\n", listener.endpoint().describe(), listener.stats().describe());
        if (last) {
            fmt::print("last packet: sequence {} from sender {:08x}, time {:.3f} s\n", last->sequence, last->senderId,
                       last->time);
        }
        std::fflush(stdout);
    }
};

Result<std::optional<Listening>> startListening(const ViewOptions& o) {
    if (o.listen.empty()) {
        return std::optional<Listening>();
    }
    VKFACE_ASSIGN(const stream::Endpoint at, stream::parseEndpoint(o.listen));
    VKFACE_ASSIGN(stream::RawUdpListener listener, stream::RawUdpListener::create({.bind = at}));
    fmt::print("listening on {} for raw weights packets\n", listener.endpoint().describe());
    std::fflush(stdout);
    // Ctrl-C (or a kill) ends the view normally, so that the counts are printed.
    std::signal(SIGINT, requestStop);
    std::signal(SIGTERM, requestStop);
    return std::optional<Listening>(Listening{std::move(listener)});
}

// --no-window: one offscreen frame per newest accepted packet, until --frames or a stop signal.
Result<void> runHeadless(const ViewOptions& o, const GlobalOptions& global, const Avatar& avatar, const ViewSpec& view,
                         Listening& listening) {
    std::unique_ptr<DeviceContext> device = openDevice(global);
    if (!device) {
        return makeError("no Vulkan device");
    }
    fmt::print("device: {}\n", device->describe());
    std::fflush(stdout);
    const auto width = std::uint32_t(o.width), height = std::uint32_t(o.height);
    VKFACE_ASSIGN(GpuAvatar gpu, GpuAvatar::create(*device, avatar.mesh, avatar.rig.matrix));
    VKFACE_ASSIGN(OffscreenRenderer renderer, OffscreenRenderer::create(*device, gpu, width, height));
    const FrameSetup setup = frameSetup(view, avatar.mesh, width, height);
    std::optional<Image> image;
    int drawn = 0;
    while (gStop == 0 && (o.frames == 0 || drawn < o.frames)) {
        if (!listening.update(std::chrono::milliseconds(100))) {
            continue;
        }
        renderer.setWeights(listening.weights);
        VKFACE_ASSIGN(image, renderer.render(setup));
        ++drawn;
    }
    fmt::print("rendered {} frame{}\n", drawn, drawn == 1 ? "" : "s");
    listening.printSummary();
    if (!o.out.empty()) {
        if (!image) {
            return makeError(fmt::format("no packet arrived, so there is no frame to write to {}", o.out));
        }
        VKFACE_TRY(writePng(o.out, *image));
        fmt::print("wrote the last frame to {}\n", o.out);
    }
    return {};
}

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
    std::vector<std::vector<float>> track; // rig weights per frame
    if (!o.weights.empty()) {
        VKFACE_ASSIGN(const rig::LabelTable labels, rig::readLabels(o.weights));
        for (std::size_t r = 0; r < labels.rows(); ++r) {
            track.push_back(labels.rigWeights(r));
        }
    }
    ViewSpec view;
    VKFACE_ASSIGN(view.kind, parseViewKind(o.view));
    if (!o.listen.empty() && !o.weights.empty()) {
        return makeError("--listen and --weights both give the weights: choose one");
    }
    if (o.noWindow && o.listen.empty()) {
        return makeError("--no-window renders what --listen receives: give --listen [ADDR:]PORT "
                         "(`vkface render` draws a CSV headless)");
    }
    if (!o.out.empty() && !o.noWindow) {
        return makeError("--out writes the last frame of --no-window; add --no-window");
    }
    VKFACE_ASSIGN(std::optional<Listening> listening, startListening(o));
    if (o.noWindow) {
        return runHeadless(o, global, avatar, view, *listening);
    }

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
    while (!window.shouldClose() && gStop == 0) {
        window.pollEvents();
        if (window.framebufferSize().width == 0 || window.framebufferSize().height == 0) {
            window.waitEvents(0.1); // minimised: nothing to draw
            continue;
        }
        const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
        if (listening) {
            listening->update(std::chrono::milliseconds(0));
        }
        const std::vector<float> weights = listening ? listening->weights
                                           : track.empty()
                                               ? tourWeights(seconds)
                                               : track[static_cast<std::size_t>(seconds * o.fps) % track.size()];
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
    if (listening) {
        listening->printSummary();
    }
    return {};
}

void setupView(CLI::App& cmd, GlobalOptions& global) {
    static ViewOptions o;
    cmd.description("Show an avatar in a window, animated by rig weights, by the raw weights stream of `vkface run` "
                    "(--listen) or by a tour of the rig's shapes");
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
    cmd.add_option("--listen", o.listen,
                   "receive the raw weights stream on [ADDR:]PORT (ADDR defaults to 127.0.0.1; 0.0.0.0 for other "
                   "machines; PORT 0 picks a free one). The counts of packets received and dropped are printed at "
                   "exit");
    cmd.add_flag("--no-window", o.noWindow,
                 "with --listen: render each newest packet offscreen instead of in a window (--frames counts them)");
    cmd.add_option("--out", o.out, "with --no-window: write the last frame to this PNG file");
    cmd.callback([&global] {
        if (Result<void> r = runView(o, global); !r) {
            fail(r.error().message);
        }
    });
}

} // namespace

VKFACE_COMMAND(view, setupView);

} // namespace vkface::tools
