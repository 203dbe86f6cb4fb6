// vkface render-bench: frames per second of the renderer (deform passes + raster) with every rig weight
// changing every frame. It first checks the output (the deformed vertices against Eq. 1 on the host, and an
// image that is not empty and changes with the weights), then times, and prints medians with the device.
#include "tools/commands.hpp"
#include "tools/options.hpp"

#include "renderer/avatar.hpp"
#include "renderer/gpu_avatar.hpp"
#include "renderer/offscreen.hpp"
#include "rig/rig.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <random>
#include <time.h>

namespace vkface::tools {

namespace {

using namespace vkface::renderer;
using Clock = std::chrono::steady_clock;

struct BenchOptions {
    std::vector<std::string> avatars{"reference"};
    std::string view = "front";
    int width = 640, height = 480;
    int frames = 200, warmup = 10;
};

std::vector<float> randomWeights(std::mt19937& rng, std::size_t count) {
    std::vector<float> w(count);
    for (float& v : w) {
        v = static_cast<float>(rng() >> 8) / 16777216.0f;
    }
    return w;
}

// Pixels that differ from the background colour by more than a few levels.
double coverage(const Image& image) {
    std::size_t differ = 0;
    const std::size_t n = std::size_t(image.width) * image.height;
    for (std::size_t i = 0; i < n; ++i) {
        int d = 0;
        for (std::uint32_t c = 0; c < image.channels; ++c) {
            d += std::abs(int(image.pixels[i * image.channels + c]) - int(image.pixels[c]));
        }
        differ += d > 12 ? 1 : 0;
    }
    return double(differ) / double(n);
}

Result<void> verify(DeviceContext& device, const Avatar& avatar, const GpuAvatar& gpu, OffscreenRenderer& renderer,
                    const FrameSetup& setup, std::mt19937& rng) {
    renderer.setWeights(std::vector<float>(gpu.inputCount(), 0.0f));
    VKFACE_ASSIGN(Image neutral, renderer.render(setup));
    const std::vector<float> weights = randomWeights(rng, gpu.inputCount());
    renderer.setWeights(weights);
    VKFACE_ASSIGN(Image posed, renderer.render(setup));

    std::vector<float> positions(std::size_t(gpu.vertexCount()) * 4);
    VKFACE_TRY(downloadBytes(device, gpu.positions(), 0, std::as_writable_bytes(std::span(positions))));
    const std::vector<glm::dvec3> reference = deformReference(avatar.mesh, avatar.rig.matrix.apply(weights));
    double worst = 0.0;
    for (std::size_t v = 0; v < reference.size(); ++v) {
        const glm::dvec3 got(positions[4 * v], positions[4 * v + 1], positions[4 * v + 2]);
        worst = std::max(worst, glm::length(got - reference[v]));
    }
    const double covered = coverage(neutral);
    const ImageDifference change = compareImages(neutral, posed, 8);
    fmt::print("  check: deformed vertices vs Eq. 1 on the host: max error {:.2e} m; avatar covers {:.0f}% of the "
               "image; {:.1f}% of pixels change with the weights\n",
               worst, 100.0 * covered, 100.0 * change.fractionOver);
    if (worst > 1e-5) {
        return makeError(fmt::format("the deformed vertices differ from Eq. 1 by {:.2e} m", worst));
    }
    if (covered < 0.02) {
        return makeError("the rendered image is empty (the avatar covers under 2% of it)");
    }
    if (change.fractionOver < 0.001) {
        return makeError("the rendered image does not change with the weights");
    }
    return {};
}

struct Timing {
    double medianMs, p90Ms;
    double cpuMs; // process CPU time per frame, all threads (lavapipe renders on the CPU)
};

double processCpuMs() {
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return double(t.tv_sec) * 1e3 + double(t.tv_nsec) * 1e-6;
}

template <class Frame>
Result<Timing> timeFrames(int warmup, int frames, Frame&& frame) {
    std::vector<double> ms;
    double cpuStart = 0.0;
    for (int i = 0; i < warmup + frames; ++i) {
        if (i == warmup) {
            cpuStart = processCpuMs();
        }
        const auto start = Clock::now();
        VKFACE_TRY(frame());
        const double elapsed = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
        if (i >= warmup) {
            ms.push_back(elapsed);
        }
    }
    const double cpu = (processCpuMs() - cpuStart) / frames;
    std::sort(ms.begin(), ms.end());
    return Timing{ms[ms.size() / 2], ms[std::min(ms.size() - 1, ms.size() * 9 / 10)], cpu};
}

Result<void> benchAvatar(DeviceContext& device, const std::string& spec, const BenchOptions& o) {
    VKFACE_ASSIGN(Avatar avatar, loadAvatar(spec));
    VKFACE_ASSIGN(GpuAvatar gpu, GpuAvatar::create(device, avatar.mesh, avatar.rig.matrix));
    const std::uint32_t width = static_cast<std::uint32_t>(o.width), height = static_cast<std::uint32_t>(o.height);
    VKFACE_ASSIGN(OffscreenRenderer renderer, OffscreenRenderer::create(device, gpu, width, height));
    ViewSpec view;
    VKFACE_ASSIGN(view.kind, parseViewKind(o.view));
    const FrameSetup setup = frameSetup(view, avatar.mesh, width, height);
    fmt::print("{}: {} vertices, {} triangles, {} targets, {} non-zero deltas; {} view {}×{}\n", avatar.mesh.name,
               avatar.mesh.vertexCount(), avatar.mesh.triangleCount(), avatar.mesh.targets.size(),
               avatar.mesh.nonZeroDeltas(), viewKindName(view.kind), width, height);

    std::mt19937 rng(1234);
    VKFACE_TRY(verify(device, avatar, gpu, renderer, setup, rng));
    std::vector<std::vector<float>> weights;
    for (int i = 0; i < 64; ++i) {
        weights.push_back(randomWeights(rng, gpu.inputCount()));
    }
    int next = 0;
    VKFACE_ASSIGN(Timing onDevice, timeFrames(o.warmup, o.frames, [&]() -> Result<void> {
                      renderer.setWeights(weights[std::size_t(next++ % 64)]);
                      return renderer.draw(setup);
                  }));
    VKFACE_ASSIGN(Timing toHost, timeFrames(o.warmup, o.frames, [&]() -> Result<void> {
                      renderer.setWeights(weights[std::size_t(next++ % 64)]);
                      VKFACE_ASSIGN(Image image, renderer.render(setup));
                      return image.pixels.empty() ? Result<void>(makeError("no pixels")) : Result<void>();
                  }));
    VKFACE_ASSIGN(HostWeights hostWeights, HostWeights::create(device, gpu.inputCount(), "bench weights"));
    VKFACE_ASSIGN(DescriptorArena arena, DescriptorArena::create(device, "bench deform"));
    VKFACE_ASSIGN(Timing deformOnly, timeFrames(o.warmup, o.frames, [&]() -> Result<void> {
                      hostWeights.set(weights[std::size_t(next++ % 64)]);
                      arena.reset();
                      Result<void> recorded;
                      VKFACE_TRY(device.submitAndWait(
                          [&](VkCommandBuffer cmd) {
                              Recorder recorder(device, cmd, arena);
                              gpu.record(recorder, hostWeights.source());
                              recorded = recorder.finish();
                          },
                          "the deform passes"));
                      return recorded;
                  }));
    fmt::print("  deform passes alone (retarget, deform, normals):  median {:.2f} ms, p90 {:.2f} ms, CPU {:.2f} ms\n",
               deformOnly.medianMs, deformOnly.p90Ms, deformOnly.cpuMs);
    fmt::print("  frame (deform + raster, image left on the device): median {:.2f} ms ({:.1f} fps), p90 {:.2f} ms, CPU "
               "{:.2f} ms\n",
               onDevice.medianMs, 1000.0 / onDevice.medianMs, onDevice.p90Ms, onDevice.cpuMs);
    fmt::print("  frame with the image read back to the host:      median {:.2f} ms ({:.1f} fps), p90 {:.2f} ms, CPU "
               "{:.2f} ms\n",
               toHost.medianMs, 1000.0 / toHost.medianMs, toHost.p90Ms, toHost.cpuMs);
    return {};
}

void setupRenderBench(CLI::App& cmd, GlobalOptions& global) {
    static BenchOptions o;
    cmd.description("Time the renderer: frames per second with all rig weights changing every frame");
    cmd.add_option("--avatar", o.avatars, "'reference' or glTF files (repeatable)")->capture_default_str();
    cmd.add_option("--view", o.view, "front, mouth or eye")->capture_default_str();
    cmd.add_option("--width", o.width, "image width")->capture_default_str()->check(countIn(1, 8192));
    cmd.add_option("--height", o.height, "image height")->capture_default_str()->check(countIn(1, 8192));
    cmd.add_option("--frames", o.frames, "timed frames")->capture_default_str()->check(countIn(1, 100000));
    cmd.add_option("--warmup", o.warmup, "untimed frames first")->capture_default_str()->check(countIn(0, 10000));
    cmd.callback([&global] {
        std::unique_ptr<DeviceContext> device = openDevice(global);
        if (!device) {
            return;
        }
        fmt::print("device: {}\n", device->describe());
        for (const std::string& spec : o.avatars) {
            if (Result<void> r = benchAvatar(*device, spec, o); !r) {
                fail(fmt::format("{}: {}", spec, r.error().message));
                return;
            }
        }
    });
}

} // namespace

// Registered by hand: a command's name may have a hyphen, a C++ identifier may not.
static const CommandRegistration kRenderBench("render-bench", setupRenderBench);

} // namespace vkface::tools
