// What a V4L2 camera offers (formats, frame sizes, frame rates) and the choice of the offered mode nearest
// to what the pipeline wants: 640×480 @ 30 for the mouth camera, 320×240 @ 60 for the IR eye camera.
#pragma once

#include "capture/source.hpp"
#include "capture/v4l2_api.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace vkface::capture {

struct V4l2FrameRates {
    double minFps = 0; // equal to maxFps for a discrete rate
    double maxFps = 0;
};

struct V4l2FrameSize {
    std::uint32_t width = 0;
    std::uint32_t height = 0;
    std::vector<V4l2FrameRates> rates; // empty when the driver does not enumerate intervals
};

struct V4l2Format {
    std::uint32_t fourcc = 0;
    std::string description;
    bool compressed = false;
    bool emulated = false; // offered by libv4l2's conversion, not the camera itself
    std::vector<V4l2FrameSize> sizes;
};

struct V4l2DeviceInfo {
    std::string path;
    std::string card; // the camera's name
    std::string driver;
    std::string busInfo;    // where it is plugged in; stable across unplug and replug into the same port
    bool streaming = false; // mmap streaming I/O
    bool readWrite = false; // read() I/O
    std::vector<V4l2Format> formats;
};

// The fourcc as text ("YUYV", "MJPG").
std::string fourccName(std::uint32_t fourcc);
// Whether the camera code converts this camera format to the engine's formats.
bool isDecodable(std::uint32_t fourcc);

// The message for a failed open(2) of a camera node: busy, permission denied, absent.
Error v4l2OpenError(const std::string& path, int error);

// Opens `path`, queries it and closes it. Fails for a node that is not a video capture device (metadata
// nodes that UVC cameras also create), with a message that says which.
Result<V4l2DeviceInfo> queryDevice(V4l2Api& api, const std::string& path);
// Every video capture device present now; nodes that cannot be opened are skipped.
std::vector<V4l2DeviceInfo> listCameras(V4l2Api& api);

struct CameraRequest {
    std::uint32_t width = 640;
    std::uint32_t height = 480;
    double fps = 30;
    PixelFormat output = PixelFormat::Rgb8;
};

// The mouth camera of the paper (640×480 @ 30, RGB) and its IR eye camera (320×240 @ 60, grayscale).
CameraRequest mouthCameraRequest();
CameraRequest eyeCameraRequest();

struct CameraMode {
    std::uint32_t fourcc = 0;
    std::uint32_t width = 0;
    std::uint32_t height = 0;
    double fps = 0; // 0 when the camera does not say
};

// The offered mode nearest to `request`, among formats the camera code decodes: the frame size nearest in
// area and shape (the larger on a tie, since the pipeline crops and shrinks), then the nearest frame rate
// (the faster on a tie), then the format that costs least to turn into `request.output`. Fails when the
// camera offers nothing decodable, naming what it offers.
Result<CameraMode> chooseMode(const V4l2DeviceInfo& device, const CameraRequest& request);

} // namespace vkface::capture
