#include "capture/camera_payloads.hpp"
#include "capture/scripted_v4l2.hpp"
#include "capture/v4l2_device.hpp"

#include <gtest/gtest.h>
#include <linux/videodev2.h>

namespace vkface::capture {
namespace {

ScriptedCamera cameraWith(std::vector<ScriptedFormat> formats, std::string path = "/dev/video0") {
    ScriptedCamera c;
    c.path = std::move(path);
    c.formats = std::move(formats);
    c.payload = testPatternPayload();
    return c;
}

ScriptedFormat yuyv(std::vector<ScriptedFrameSize> sizes) {
    return {V4L2_PIX_FMT_YUYV, "YUYV 4:2:2", false, std::move(sizes)};
}
ScriptedFormat mjpeg(std::vector<ScriptedFrameSize> sizes) {
    return {V4L2_PIX_FMT_MJPEG, "Motion-JPEG", true, std::move(sizes)};
}
ScriptedFormat grey(std::vector<ScriptedFrameSize> sizes) {
    return {V4L2_PIX_FMT_GREY, "8-bit Greyscale", false, std::move(sizes)};
}

V4l2DeviceInfo query(ScriptedCamera camera) {
    ScriptedV4l2 api;
    const std::string path = camera.path;
    api.add(std::move(camera));
    Result<V4l2DeviceInfo> info = queryDevice(api, path);
    EXPECT_TRUE(info.ok()) << (info.ok() ? "" : info.error().message);
    EXPECT_EQ(api.openFds(), 0);
    return info.ok() ? info.value() : V4l2DeviceInfo{};
}

TEST(V4l2Device, QueriesFormatsSizesAndRates) {
    ScriptedCamera c = cameraWith({yuyv({{640, 480, {30, 15}}, {320, 240, {60, 30}}}), mjpeg({{1280, 720, {30}}})});
    c.card = "USB Camera-B4.09.24.1";
    c.busInfo = "usb-0000:00:14.0-2";
    const V4l2DeviceInfo info = query(c);
    EXPECT_EQ(info.card, "USB Camera-B4.09.24.1");
    EXPECT_EQ(info.busInfo, "usb-0000:00:14.0-2");
    EXPECT_TRUE(info.streaming);
    EXPECT_FALSE(info.readWrite);
    ASSERT_EQ(info.formats.size(), 2u);
    EXPECT_EQ(fourccName(info.formats[0].fourcc), "YUYV");
    EXPECT_FALSE(info.formats[0].compressed);
    ASSERT_EQ(info.formats[0].sizes.size(), 2u);
    EXPECT_EQ(info.formats[0].sizes[1].width, 320u);
    ASSERT_EQ(info.formats[0].sizes[1].rates.size(), 2u);
    EXPECT_DOUBLE_EQ(info.formats[0].sizes[1].rates[0].maxFps, 60);
    EXPECT_EQ(fourccName(info.formats[1].fourcc), "MJPG");
    EXPECT_TRUE(info.formats[1].compressed);
    EXPECT_EQ(info.formats[1].sizes[0].height, 720u);
}

TEST(V4l2Device, ChoosesTheOfferedModeNearestTheRequest) {
    // A PlayStation Eye-like offer: YUYV at two sizes and several rates.
    const V4l2DeviceInfo eyeToy =
        query(cameraWith({yuyv({{640, 480, {60, 50, 40, 30, 15}}, {320, 240, {187, 60, 30}}})}));
    Result<CameraMode> mouth = chooseMode(eyeToy, mouthCameraRequest());
    ASSERT_TRUE(mouth.ok());
    EXPECT_EQ(mouth->width, 640u);
    EXPECT_EQ(mouth->height, 480u);
    EXPECT_DOUBLE_EQ(mouth->fps, 30);

    Result<CameraMode> eye = chooseMode(eyeToy, eyeCameraRequest());
    ASSERT_TRUE(eye.ok());
    EXPECT_EQ(eye->width, 320u);
    EXPECT_DOUBLE_EQ(eye->fps, 60);

    // No exact size: the nearest in area and shape, the larger on a tie; then the nearest rate.
    const V4l2DeviceInfo webcam = query(cameraWith({mjpeg({{352, 288, {30}}, {1280, 720, {30, 10}}})}));
    Result<CameraMode> nearest = chooseMode(webcam, mouthCameraRequest());
    ASSERT_TRUE(nearest.ok());
    EXPECT_EQ(nearest->width, 352u); // 1280x720 is as far in area, and wider than 4:3
    const V4l2DeviceInfo tie = query(cameraWith({mjpeg({{320, 240, {30}}, {1280, 960, {10, 30}}})}));
    nearest = chooseMode(tie, mouthCameraRequest());
    ASSERT_TRUE(nearest.ok());
    EXPECT_EQ(nearest->width, 1280u);
    EXPECT_DOUBLE_EQ(nearest->fps, 30);

    // At equal size and rate, the format cheapest to convert: GREY for the eye, YUYV over MJPEG for colour.
    const V4l2DeviceInfo both =
        query(cameraWith({mjpeg({{640, 480, {30}}, {320, 240, {60}}}), yuyv({{640, 480, {30}}, {320, 240, {60}}}),
                          grey({{320, 240, {60}}})}));
    EXPECT_EQ(chooseMode(both, mouthCameraRequest())->fourcc, static_cast<std::uint32_t>(V4L2_PIX_FMT_YUYV));
    EXPECT_EQ(chooseMode(both, eyeCameraRequest())->fourcc, static_cast<std::uint32_t>(V4L2_PIX_FMT_GREY));

    // A rate the size does not offer: the nearest one, the faster on a tie.
    const V4l2DeviceInfo slow = query(cameraWith({yuyv({{640, 480, {15, 60}}})}));
    EXPECT_DOUBLE_EQ(chooseMode(slow, mouthCameraRequest())->fps, 60);
}

TEST(V4l2Device, RejectsCamerasOfferingNothingDecodable) {
    const V4l2DeviceInfo h264 = query(cameraWith({{V4L2_PIX_FMT_H264, "H.264", true, {{1920, 1080, {30}}}}}));
    Result<CameraMode> mode = chooseMode(h264, mouthCameraRequest());
    ASSERT_FALSE(mode.ok());
    EXPECT_NE(mode.error().message.find("H264"), std::string::npos) << mode.error().message;
    EXPECT_NE(mode.error().message.find("--libv4l2"), std::string::npos) << mode.error().message;
}

TEST(V4l2Device, ListsOnlyVideoCaptureNodes) {
    ScriptedV4l2 api;
    ScriptedCamera camera = cameraWith({yuyv({{640, 480, {30}}})}, "/dev/video0");
    ScriptedCamera metadata = cameraWith({yuyv({{640, 480, {30}}})}, "/dev/video1");
    metadata.metadataOnly = true;
    api.add(camera);
    api.add(metadata);
    const std::vector<V4l2DeviceInfo> cameras = listCameras(api);
    ASSERT_EQ(cameras.size(), 1u);
    EXPECT_EQ(cameras[0].path, "/dev/video0");
    Result<V4l2DeviceInfo> info = queryDevice(api, "/dev/video1");
    ASSERT_FALSE(info.ok());
    EXPECT_NE(info.error().message.find("not a video capture device"), std::string::npos);
    EXPECT_EQ(api.openFds(), 0);
}

TEST(V4l2Device, NamesFourccs) {
    EXPECT_EQ(fourccName(V4L2_PIX_FMT_MJPEG), "MJPG");
    EXPECT_EQ(fourccName(V4L2_PIX_FMT_GREY), "GREY");
    EXPECT_EQ(fourccName(V4L2_PIX_FMT_RGB24), "RGB3");
    EXPECT_TRUE(isDecodable(V4L2_PIX_FMT_UYVY));
    EXPECT_FALSE(isDecodable(V4L2_PIX_FMT_H264));
}

} // namespace
} // namespace vkface::capture
