// `vkface bench-capture`: what capture costs per frame. For 640×480 MJPEG and YUYV (the mouth camera) and
// 320×240 GREY and YUYV (the eye camera): the CPU time of decoding one frame into the engine's format, and
// the capture-to-frame latency (driver timestamp to the converted frame in the caller's hands) through the
// real camera code over a scripted device pacing frames at the camera's rate. Decoded output is checked
// against the source image before anything is timed. With --device, also a real camera's latency.
#include "capture/camera_payloads.hpp"
#include "capture/clock.hpp"
#include "capture/pixel_convert.hpp"
#include "capture/scripted_v4l2.hpp"
#include "capture/v4l2_camera.hpp"
#include "tools/commands.hpp"
#include "tools/options.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <fmt/format.h>
#include <fstream>
#include <linux/videodev2.h>
#include <thread>

namespace vkface::tools {

namespace {

struct BenchOptions {
    int frames = 120;
    std::string device;
    bool libv4l2 = false;
};

struct Case {
    const char* name;
    std::uint32_t fourcc;
    std::uint32_t width;
    std::uint32_t height;
    double fps;
    capture::PixelFormat output;
    double tolerance; // mean absolute error allowed against the source image
};

std::int64_t threadCpuNs() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * capture::kNsPerSecond + ts.tv_nsec;
}

struct Stats {
    double median = 0;
    double p90 = 0;
};

Stats summarize(std::vector<double> values) {
    std::sort(values.begin(), values.end());
    if (values.empty()) {
        return {};
    }
    return {values[values.size() / 2], values[std::min(values.size() - 1, values.size() * 9 / 10)]};
}

std::string machineName() {
    std::ifstream cpuinfo("/proc/cpuinfo");
    std::string model = "unknown CPU";
    for (std::string line; std::getline(cpuinfo, line);) {
        if (line.starts_with("model name")) {
            model = line.substr(line.find(':') + 2);
            break;
        }
    }
    return fmt::format("{}, {} hardware threads", model, std::thread::hardware_concurrency());
}

// The decoded frame against the image that was encoded; an error when they differ beyond the tolerance.
Result<void> verify(const Case& c, const capture::Frame& frame, const std::vector<std::uint8_t>& rgb) {
    double sum = 0;
    const std::size_t pixels = static_cast<std::size_t>(c.width) * c.height;
    for (std::size_t i = 0; i < pixels; ++i) {
        const std::uint8_t* want = &rgb[i * 3];
        if (c.output == capture::PixelFormat::Gray8) {
            const bool limitedRange = c.fourcc == V4L2_PIX_FMT_YUYV; // YUV luma is 16-235
            double luma = 0.299 * want[0] + 0.587 * want[1] + 0.114 * want[2];
            luma = limitedRange ? 16 + luma * 219 / 255 : luma;
            sum += std::abs(frame.pixels[i] - luma);
        } else {
            for (int k = 0; k < 3; ++k) {
                sum += std::abs(static_cast<double>(frame.pixels[i * 3 + k]) - want[k]) / 3;
            }
        }
    }
    const double error = sum / static_cast<double>(pixels);
    if (frame.width != c.width || frame.height != c.height || frame.format != c.output || error > c.tolerance) {
        return makeError(fmt::format("{}: the decoded frame is wrong (mean error {:.2f}, {}x{} {})", c.name, error,
                                     frame.width, frame.height, capture::pixelFormatName(frame.format)));
    }
    return {};
}

std::vector<std::uint8_t> encodePayload(std::uint32_t fourcc, const std::vector<std::uint8_t>& rgb, std::uint32_t w,
                                        std::uint32_t h) {
    switch (fourcc) {
    case V4L2_PIX_FMT_MJPEG:
        return capture::encodeMjpeg(rgb, w, h);
    case V4L2_PIX_FMT_YUYV:
        return capture::encodeYuyv(rgb, w, h);
    default:
        return capture::encodeGrey(rgb, w, h);
    }
}

Result<void> benchCase(const Case& c, int frames) {
    constexpr int kDistinct = 8;
    std::vector<std::vector<std::uint8_t>> images;
    std::vector<std::vector<std::uint8_t>> payloads;
    std::uint32_t noise = 12345;
    for (int i = 0; i < kDistinct; ++i) {
        // Sensor-like noise on the smooth pattern, so JPEG decodes about as hard as a camera's frames do.
        std::vector<std::uint8_t> rgb = capture::testPattern(static_cast<std::uint64_t>(i), c.width, c.height);
        for (std::uint8_t& v : rgb) {
            noise = noise * 1664525u + 1013904223u;
            v = static_cast<std::uint8_t>(std::clamp(static_cast<int>(v) + static_cast<int>(noise >> 28) - 8, 0, 255));
        }
        payloads.push_back(encodePayload(c.fourcc, rgb, c.width, c.height));
        images.push_back(std::move(rgb));
    }

    capture::Frame frame;
    std::vector<double> cpuMs;
    std::vector<double> wallMs;
    for (int i = 0; i < frames; ++i) {
        const auto& payload = payloads[static_cast<std::size_t>(i % kDistinct)];
        const std::int64_t cpu0 = threadCpuNs();
        const std::int64_t wall0 = capture::monotonicNs();
        VKFACE_TRY(capture::convertPayload({c.fourcc, c.width, c.height, 0, payload}, c.output, frame));
        wallMs.push_back(static_cast<double>(capture::monotonicNs() - wall0) / 1e6);
        cpuMs.push_back(static_cast<double>(threadCpuNs() - cpu0) / 1e6);
        if (i < kDistinct) {
            VKFACE_TRY(verify(c, frame, images[static_cast<std::size_t>(i)]));
        }
    }

    capture::ScriptedV4l2 device;
    capture::ScriptedCamera camera;
    camera.card = "bench camera";
    camera.paced = true;
    camera.formats = {{c.fourcc, c.name, c.fourcc == V4L2_PIX_FMT_MJPEG, {{c.width, c.height, {c.fps}}}}};
    camera.payload = [&payloads](std::uint64_t index, std::uint32_t, std::uint32_t, std::uint32_t) {
        return payloads[index % kDistinct];
    };
    device.add(camera);
    capture::CameraOptions options;
    options.device = "/dev/video0";
    options.request = {c.width, c.height, c.fps, c.output};
    VKFACE_ASSIGN(std::unique_ptr<capture::V4l2Camera> source, capture::V4l2Camera::open(device, options));
    std::vector<double> latencyMs;
    for (int i = 0; i < frames + 5; ++i) {
        VKFACE_ASSIGN(capture::SourceEvent event, source->next(frame));
        const std::int64_t now = capture::monotonicNs();
        if (event != capture::SourceEvent::Frame) {
            return makeError(
                fmt::format("{}: the scripted camera did not deliver ({})", c.name, capture::sourceEventName(event)));
        }
        if (i < kDistinct) {
            VKFACE_TRY(verify(c, frame, images[static_cast<std::size_t>(frame.sequence % kDistinct)]));
        }
        if (i >= 5) { // after the queue has settled
            latencyMs.push_back(static_cast<double>(now - frame.timeNs) / 1e6);
        }
    }
    const Stats cpu = summarize(cpuMs);
    const Stats wall = summarize(wallMs);
    const Stats latency = summarize(latencyMs);
    fmt::print("{:<18} {:>9.3f} {:>9.3f} {:>10.3f} {:>12.3f} {:>9.3f} {:>9}\n", c.name, cpu.median, cpu.p90,
               wall.median, latency.median, latency.p90, source->stats().dropped);
    return {};
}

Result<void> benchDevice(const BenchOptions& o) {
    capture::CameraOptions options;
    options.device = o.device;
    options.request = capture::mouthCameraRequest();
    VKFACE_ASSIGN(std::unique_ptr<capture::V4l2Camera> camera,
                  capture::V4l2Camera::open(o.libv4l2 ? capture::libV4l2() : capture::kernelV4l2(), options));
    fmt::print("\n{}\n", camera->describe());
    capture::Frame frame;
    std::vector<double> latencyMs;
    std::vector<double> cpuMs;
    for (int i = 0; i < o.frames + 5; ++i) {
        const std::int64_t cpu0 = threadCpuNs();
        VKFACE_ASSIGN(capture::SourceEvent event, camera->next(frame));
        const std::int64_t now = capture::monotonicNs();
        if (event == capture::SourceEvent::Frame && i >= 5) {
            latencyMs.push_back(static_cast<double>(now - frame.timeNs) / 1e6);
            cpuMs.push_back(static_cast<double>(threadCpuNs() - cpu0) / 1e6);
        }
    }
    const Stats latency = summarize(latencyMs);
    const Stats cpu = summarize(cpuMs);
    fmt::print("real camera: {} frames; latency median {:.3f} ms (p90 {:.3f}); CPU per frame median {:.3f} ms; "
               "{} lost\n",
               latencyMs.size(), latency.median, latency.p90, cpu.median, camera->stats().dropped);
    return {};
}

void setupBenchCapture(CLI::App& cmd, GlobalOptions&) {
    static BenchOptions o;
    cmd.description("Benchmark capture: decode CPU time per frame and capture-to-frame latency, MJPEG and YUYV");
    cmd.add_option("--frames", o.frames, "Frames per measurement")->check(countIn(10, 100000));
    cmd.add_option("--device", o.device, "Also measure a real camera (/dev/videoN)");
    cmd.add_flag("--libv4l2", o.libv4l2, "Open the real camera through libv4l2");
    cmd.callback([] {
        fmt::print("capture benchmark on {}; {} frames each; times in ms\n", machineName(), o.frames);
        fmt::print("{:<18} {:>9} {:>9} {:>10} {:>12} {:>9} {:>9}\n", "camera format", "cpu med", "cpu p90", "wall med",
                   "latency med", "lat p90", "lost");
        const Case cases[] = {
            {"MJPG 640x480 rgb8", V4L2_PIX_FMT_MJPEG, 640, 480, 30, capture::PixelFormat::Rgb8, 5},
            {"YUYV 640x480 rgb8", V4L2_PIX_FMT_YUYV, 640, 480, 30, capture::PixelFormat::Rgb8, 5},
            {"GREY 320x240 gray8", V4L2_PIX_FMT_GREY, 320, 240, 60, capture::PixelFormat::Gray8, 1},
            {"YUYV 320x240 gray8", V4L2_PIX_FMT_YUYV, 320, 240, 60, capture::PixelFormat::Gray8, 1},
        };
        for (const Case& c : cases) {
            if (Result<void> r = benchCase(c, o.frames); !r) {
                fail(r.error().message);
                return;
            }
        }
        fmt::print("latency: from the driver's timestamp to the converted frame returned by next(), through the "
                   "scripted device; a real camera adds its transfer time\n");
        if (!o.device.empty()) {
            if (Result<void> r = benchDevice(o); !r) {
                fail(r.error().message);
            }
        }
    });
}

} // namespace

VKFACE_COMMAND(bench_capture, setupBenchCapture);

} // namespace vkface::tools
