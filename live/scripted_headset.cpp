#include "live/scripted_headset.hpp"

#include "capture/camera_payloads.hpp"
#include "capture/scripted_v4l2.hpp"

#include <linux/videodev2.h>

#include <memory>

namespace vkface::live {

namespace {

// A few distinct frames, encoded once: encoding each frame anew would load the machine the benchmark measures.
constexpr std::uint64_t kDistinct = 16;

capture::ScriptedCamera camera(std::string path, std::string card, std::uint32_t fourcc, std::uint32_t w,
                               std::uint32_t h, double fps) {
    std::vector<std::vector<std::uint8_t>> payloads;
    for (std::uint64_t i = 0; i < kDistinct; ++i) {
        const std::vector<std::uint8_t> rgb = capture::testPattern(i, w, h);
        payloads.push_back(fourcc == V4L2_PIX_FMT_GREY ? capture::encodeGrey(rgb, w, h)
                                                       : capture::encodeYuyv(rgb, w, h));
    }
    capture::ScriptedCamera c;
    c.path = std::move(path);
    c.card = std::move(card);
    c.busInfo = "usb-scripted-" + c.path;
    c.paced = true;
    c.formats = {{fourcc, fourcc == V4L2_PIX_FMT_GREY ? "Greyscale" : "YUYV 4:2:2", false, {{w, h, {fps}}}}};
    c.payload = [payloads = std::move(payloads)](std::uint64_t index, std::uint32_t, std::uint32_t, std::uint32_t) {
        return payloads[index % kDistinct];
    };
    return c;
}

} // namespace

Result<LiveSources> openScriptedHeadset() {
    auto api = std::make_shared<capture::ScriptedV4l2>();
    api->add(camera("/dev/video0", "Scripted mouth camera", V4L2_PIX_FMT_YUYV, 640, 480, 30));
    api->add(camera("/dev/video1", "Scripted eye camera", V4L2_PIX_FMT_GREY, 320, 240, 60));
    VKFACE_ASSIGN(LiveSources s, openCameraSources({.mouth = "/dev/video0", .eye = "/dev/video1", .imu = {}}, *api,
                                                   capture::systemHid()));
    s.description = "scripted cameras (in memory, through the V4L2 camera code): " + s.description;
    s.owner = api;
    return s;
}

} // namespace vkface::live
