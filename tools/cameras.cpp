// `vkface cameras`: the V4L2 cameras present, with what each offers, and (--hid) the HID devices an IMU
// could be among.
#include "capture/hid_api.hpp"
#include "capture/imu_report.hpp"
#include "capture/v4l2_device.hpp"
#include "tools/commands.hpp"

#include <fmt/format.h>

namespace vkface::tools {

namespace {

struct CamerasOptions {
    bool hid = false;
    bool libv4l2 = false;
};

void printCamera(const capture::V4l2DeviceInfo& c) {
    fmt::print("{}: {} (driver {}, {})\n", c.path, c.card, c.driver, c.busInfo);
    fmt::print("  I/O: {}{}\n", c.streaming ? "mmap streaming" : "",
               c.readWrite ? (c.streaming ? ", read()" : "read()") : "");
    for (const capture::V4l2Format& f : c.formats) {
        fmt::print("  {} \"{}\"{}{}{}\n", capture::fourccName(f.fourcc), f.description,
                   f.compressed ? " compressed" : "", f.emulated ? " (converted by libv4l2)" : "",
                   capture::isDecodable(f.fourcc) ? "" : " (not decoded by vkface)");
        for (const capture::V4l2FrameSize& s : f.sizes) {
            std::string rates;
            for (const capture::V4l2FrameRates& r : s.rates) {
                rates += rates.empty() ? "" : ", ";
                rates += r.minFps == r.maxFps ? fmt::format("{:.4g}", r.maxFps)
                                              : fmt::format("{:.4g}-{:.4g}", r.minFps, r.maxFps);
            }
            fmt::print("    {}x{}{}\n", s.width, s.height, rates.empty() ? "" : " @ " + rates + " fps");
        }
    }
    for (const auto& [name, request] :
         {std::pair{"mouth", capture::mouthCameraRequest()}, std::pair{"eye", capture::eyeCameraRequest()}}) {
        Result<capture::CameraMode> mode = capture::chooseMode(c, request);
        if (mode) {
            fmt::print("  as the {} camera: {} {}x{}{}\n", name, capture::fourccName(mode->fourcc), mode->width,
                       mode->height, mode->fps > 0 ? fmt::format(" @ {:.4g} fps", mode->fps) : "");
        }
    }
}

void listHid() {
    Result<std::vector<capture::HidDeviceInfo>> devices = capture::systemHid().enumerate(0, 0);
    if (!devices) {
        fail(devices.error().message);
        return;
    }
    if (devices->empty()) {
        fmt::print("no HID devices found (or no permission to read /dev/hidraw*)\n");
    }
    for (const capture::HidDeviceInfo& d : *devices) {
        const capture::ImuReportLayout layout = capture::imuLayoutFor(d.vendorId, d.productId);
        fmt::print("{:04x}:{:04x} {}: {} {} (interface {}){}\n", d.vendorId, d.productId, d.path, d.manufacturer,
                   d.product, d.interfaceNumber,
                   layout.name != "generic" ? fmt::format(" [IMU layout '{}']", layout.name) : "");
    }
}

void setupCameras(CLI::App& cmd, GlobalOptions&) {
    static CamerasOptions options;
    cmd.description("List the cameras (V4L2) with their formats, sizes and frame rates, and the modes vkface "
                    "would pick");
    cmd.add_flag("--hid", options.hid, "Also list HID devices (to find a headset IMU's VID:PID)");
    cmd.add_flag("--libv4l2", options.libv4l2, "Query through libv4l2, which adds converted formats");
    cmd.callback([] {
        capture::V4l2Api& api = options.libv4l2 ? capture::libV4l2() : capture::kernelV4l2();
        const std::vector<std::string> nodes = api.listDevices();
        if (nodes.empty()) {
            fmt::print("no cameras found (no /dev/video* nodes: is a camera plugged in, and its driver loaded?)\n");
        }
        for (const std::string& path : nodes) {
            Result<capture::V4l2DeviceInfo> info = capture::queryDevice(api, path);
            if (info) {
                printCamera(*info);
            } else {
                fmt::print("{}: {}\n", path, info.error().message);
            }
        }
        if (options.hid) {
            listHid();
        }
    });
}

} // namespace

VKFACE_COMMAND(cameras, setupCameras);

} // namespace vkface::tools
