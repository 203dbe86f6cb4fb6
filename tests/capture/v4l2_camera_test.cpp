#include "capture/camera_payloads.hpp"
#include "capture/clock.hpp"
#include "capture/scripted_v4l2.hpp"
#include "capture/v4l2_camera.hpp"

#include <cerrno>
#include <cmath>
#include <gtest/gtest.h>
#include <linux/videodev2.h>

namespace vkface::capture {
namespace {

ScriptedCamera mouthCamera(std::uint32_t fourcc = V4L2_PIX_FMT_YUYV) {
    ScriptedCamera c;
    c.card = "Scripted Mouth Camera";
    c.formats = {{fourcc, "scripted", fourcc == V4L2_PIX_FMT_MJPEG, {{640, 480, {30, 60}}, {320, 240, {60}}}}};
    c.payload = testPatternPayload();
    return c;
}

CameraOptions optionsFor(const std::string& device, CameraRequest request = mouthCameraRequest()) {
    CameraOptions o;
    o.device = device;
    o.request = request;
    o.waitMs = 100;
    o.reconnect = {1'000'000, 8'000'000};
    return o;
}

std::unique_ptr<V4l2Camera> openCamera(V4l2Api& api, const CameraOptions& options) {
    Result<std::unique_ptr<V4l2Camera>> camera = V4l2Camera::open(api, options);
    EXPECT_TRUE(camera.ok()) << (camera.ok() ? "" : camera.error().message);
    return camera.ok() ? std::move(camera).value() : nullptr;
}

// The next event that is not Idle (a few tries).
SourceEvent nextEvent(FrameSource& source, Frame& frame) {
    for (int i = 0; i < 50; ++i) {
        Result<SourceEvent> e = source.next(frame);
        EXPECT_TRUE(e.ok()) << (e.ok() ? "" : e.error().message);
        if (!e.ok()) {
            return SourceEvent::End;
        }
        if (*e != SourceEvent::Idle) {
            return *e;
        }
    }
    ADD_FAILURE() << "the source stayed idle";
    return SourceEvent::Idle;
}

// Mean absolute difference between an RGB8 frame and the test pattern it should show.
double patternError(const Frame& frame, std::uint64_t index) {
    EXPECT_EQ(frame.format, PixelFormat::Rgb8);
    const std::vector<std::uint8_t> want = testPattern(index, frame.width, frame.height);
    double sum = 0;
    for (std::size_t i = 0; i < want.size(); ++i) {
        sum += std::abs(static_cast<double>(frame.pixels[i]) - want[i]);
    }
    return sum / static_cast<double>(want.size());
}

TEST(V4l2Camera, StreamsYuyvAtTheRequestedModeWithKernelTimestamps) {
    ScriptedV4l2 api;
    api.add(mouthCamera());
    std::unique_ptr<V4l2Camera> camera = openCamera(api, optionsFor("/dev/video0"));
    ASSERT_NE(camera, nullptr);
    EXPECT_EQ(camera->mode().width, 640u);
    EXPECT_DOUBLE_EQ(camera->mode().fps, 30);
    EXPECT_TRUE(camera->usesMmap());
    EXPECT_EQ(api.liveMappings(), 4);
    Frame frame;
    std::int64_t last = 0;
    for (std::uint64_t i = 0; i < 5; ++i) {
        // V4L2 stamps a buffer in whole microseconds (a timeval), so a frame stamped in the same microsecond
        // as `before` reads up to 999 ns earlier than it.
        const std::int64_t before = monotonicNs() / 1000 * 1000;
        ASSERT_EQ(nextEvent(*camera, frame), SourceEvent::Frame);
        EXPECT_EQ(frame.sequence, i);
        EXPECT_EQ(frame.droppedBefore, 0u);
        EXPECT_EQ(frame.width, 640u);
        EXPECT_EQ(frame.rowBytes, 640u * 3);
        EXPECT_LT(patternError(frame, i), 3.0); // chroma subsampling and rounding only
        EXPECT_GT(frame.timeNs, last);
        EXPECT_GE(frame.timeNs, before);
        EXPECT_LE(frame.timeNs, monotonicNs());
        last = frame.timeNs;
    }
    EXPECT_EQ(camera->stats().delivered, 5u);
    EXPECT_EQ(camera->stats().dropped, 0u);
}

TEST(V4l2Camera, SkipsAndCountsEmptyMjpegFrames) {
    ScriptedV4l2 api;
    ScriptedCamera c = mouthCamera(V4L2_PIX_FMT_MJPEG);
    c.faults = {{2, ScriptedFault::Empty}, {3, ScriptedFault::Empty}};
    api.add(c);
    std::unique_ptr<V4l2Camera> camera = openCamera(api, optionsFor("/dev/video0"));
    ASSERT_NE(camera, nullptr);
    Frame frame;
    std::vector<std::uint64_t> sequences;
    std::vector<std::uint32_t> dropped;
    for (int i = 0; i < 4; ++i) {
        ASSERT_EQ(nextEvent(*camera, frame), SourceEvent::Frame);
        sequences.push_back(frame.sequence);
        dropped.push_back(frame.droppedBefore);
        EXPECT_LT(patternError(frame, frame.sequence), 4.0); // JPEG quality 90
    }
    EXPECT_EQ(sequences, (std::vector<std::uint64_t>{0, 1, 4, 5}));
    EXPECT_EQ(dropped, (std::vector<std::uint32_t>{0, 0, 2, 0}));
    EXPECT_EQ(camera->stats().emptyFrames, 2u);
    EXPECT_EQ(camera->stats().dropped, 2u);
}

TEST(V4l2Camera, CountsFramesLostFlaggedOrUndecodable) {
    ScriptedV4l2 api;
    ScriptedCamera c = mouthCamera(V4L2_PIX_FMT_MJPEG);
    c.faults = {
        {1, ScriptedFault::Lost}, {2, ScriptedFault::Lost}, {4, ScriptedFault::Flagged}, {6, ScriptedFault::Garbage}};
    api.add(c);
    std::unique_ptr<V4l2Camera> camera = openCamera(api, optionsFor("/dev/video0"));
    ASSERT_NE(camera, nullptr);
    Frame frame;
    std::vector<std::uint64_t> sequences;
    for (int i = 0; i < 4; ++i) {
        ASSERT_EQ(nextEvent(*camera, frame), SourceEvent::Frame);
        sequences.push_back(frame.sequence);
        EXPECT_LT(patternError(frame, frame.sequence), 4.0);
    }
    // Frames 1 and 2 never left the driver (a hole in its sequence), 4 was flagged, 6 did not decode.
    EXPECT_EQ(sequences, (std::vector<std::uint64_t>{0, 3, 5, 7}));
    const SourceStats s = camera->stats();
    EXPECT_EQ(s.dropped, 4u);
    EXPECT_EQ(s.corruptFrames, 2u);
    EXPECT_EQ(s.emptyFrames, 0u);
}

TEST(V4l2Camera, FallsBackToReadWhenTheDriverHasNoMmapStreaming) {
    for (bool reqbufsFails : {true, false}) {
        SCOPED_TRACE(reqbufsFails ? "VIDIOC_REQBUFS fails with EINVAL" : "mmap fails");
        ScriptedV4l2 api;
        ScriptedCamera c = mouthCamera();
        c.readWrite = true;
        c.reqbufsEinval = reqbufsFails;
        c.mmapFails = !reqbufsFails;
        api.add(c);
        std::unique_ptr<V4l2Camera> camera = openCamera(api, optionsFor("/dev/video0"));
        ASSERT_NE(camera, nullptr);
        EXPECT_FALSE(camera->usesMmap());
        EXPECT_EQ(api.liveMappings(), 0);
        Frame frame;
        for (std::uint64_t i = 0; i < 3; ++i) {
            ASSERT_EQ(nextEvent(*camera, frame), SourceEvent::Frame);
            EXPECT_LT(patternError(frame, i), 3.0);
        }
        EXPECT_NE(camera->describe().find("read()"), std::string::npos);
    }
}

TEST(V4l2Camera, FailsClearlyWithNeitherStreamingNorRead) {
    ScriptedV4l2 api;
    ScriptedCamera c = mouthCamera();
    c.reqbufsEinval = true;
    api.add(c);
    Result<std::unique_ptr<V4l2Camera>> camera = V4l2Camera::open(api, optionsFor("/dev/video0"));
    ASSERT_FALSE(camera.ok());
    EXPECT_NE(camera.error().message.find("neither mmap streaming nor read()"), std::string::npos)
        << camera.error().message;
    EXPECT_EQ(api.openFds(), 0);
}

TEST(V4l2Camera, ExplainsWhyACameraCannotBeOpened) {
    struct Case {
        int openErrno;
        int streamonErrno;
        const char* says;
    };
    const Case cases[] = {
        {EBUSY, 0, "busy"}, {EACCES, 0, "'video' group"}, {0, ENOSPC, "USB bandwidth"}, {0, EBUSY, "busy"}};
    for (const Case& k : cases) {
        SCOPED_TRACE(k.says);
        ScriptedV4l2 api;
        ScriptedCamera c = mouthCamera();
        c.openErrno = k.openErrno;
        c.streamonErrno = k.streamonErrno;
        api.add(c);
        Result<std::unique_ptr<V4l2Camera>> camera = V4l2Camera::open(api, optionsFor("/dev/video0"));
        ASSERT_FALSE(camera.ok());
        EXPECT_NE(camera.error().message.find(k.says), std::string::npos) << camera.error().message;
        EXPECT_NE(camera.error().message.find("/dev/video0"), std::string::npos) << camera.error().message;
        EXPECT_EQ(api.openFds(), 0);
        EXPECT_EQ(api.liveMappings(), 0);
    }
    ScriptedV4l2 none;
    Result<std::unique_ptr<V4l2Camera>> missing = V4l2Camera::open(none, optionsFor("/dev/video7"));
    ASSERT_FALSE(missing.ok());
    EXPECT_NE(missing.error().message.find("no camera at /dev/video7"), std::string::npos);
}

TEST(V4l2Camera, RecoversWhenUnpluggedAndPluggedBackUnderAnotherNode) {
    ScriptedV4l2 api;
    ScriptedCamera c = mouthCamera();
    c.faults = {{4, ScriptedFault::Unplug}};
    api.add(c);
    std::unique_ptr<V4l2Camera> camera = openCamera(api, optionsFor("/dev/video0"));
    ASSERT_NE(camera, nullptr);
    Frame frame;
    for (std::uint64_t i = 0; i < 4; ++i) {
        ASSERT_EQ(nextEvent(*camera, frame), SourceEvent::Frame);
    }
    // ENODEV mid-stream: one gap, then nothing while the camera is away, and no crash.
    ASSERT_EQ(nextEvent(*camera, frame), SourceEvent::Gap);
    EXPECT_FALSE(camera->connected());
    EXPECT_EQ(api.openFds(), 0);
    EXPECT_EQ(api.liveMappings(), 0);
    for (int i = 0; i < 3; ++i) {
        Result<SourceEvent> idle = camera->next(frame);
        ASSERT_TRUE(idle.ok());
        EXPECT_EQ(*idle, SourceEvent::Idle);
    }
    EXPECT_NE(camera->describe().find("disconnected"), std::string::npos);

    api.replug("/dev/video0", "/dev/video3");
    ASSERT_EQ(nextEvent(*camera, frame), SourceEvent::Frame);
    EXPECT_TRUE(camera->connected());
    EXPECT_EQ(camera->device().path, "/dev/video3");
    EXPECT_LT(patternError(frame, 4), 3.0);
    EXPECT_EQ(frame.sequence, 4u);
    const SourceStats s = camera->stats();
    EXPECT_EQ(s.gaps, 1u);
    EXPECT_EQ(s.reconnects, 1u);
    EXPECT_EQ(s.delivered, 5u);
    EXPECT_EQ(api.openFds(), 1);
    EXPECT_EQ(api.liveMappings(), 4);
    camera.reset();
    EXPECT_EQ(api.openFds(), 0);
    EXPECT_EQ(api.liveMappings(), 0);
}

TEST(V4l2Camera, WaitsForACameraThatComesBackBusy) {
    ScriptedV4l2 api;
    api.add(mouthCamera());
    std::unique_ptr<V4l2Camera> camera = openCamera(api, optionsFor("/dev/video0"));
    ASSERT_NE(camera, nullptr);
    Frame frame;
    ASSERT_EQ(nextEvent(*camera, frame), SourceEvent::Frame);
    api.unplug("/dev/video0");
    ASSERT_EQ(nextEvent(*camera, frame), SourceEvent::Gap);
    api.setOpenErrno("/dev/video0", EBUSY);
    api.replug("/dev/video0");
    ASSERT_TRUE(camera->next(frame).ok());
    EXPECT_NE(camera->describe().find("busy"), std::string::npos) << camera->describe();
    api.setOpenErrno("/dev/video0", 0);
    ASSERT_EQ(nextEvent(*camera, frame), SourceEvent::Frame);
    EXPECT_EQ(camera->stats().reconnects, 1u);
}

TEST(V4l2Camera, OpensByNameAndSaysWhichCamerasThereAre) {
    ScriptedV4l2 api;
    ScriptedCamera other = mouthCamera();
    other.path = "/dev/video0";
    other.card = "Integrated Webcam";
    ScriptedCamera eye = mouthCamera();
    eye.path = "/dev/video2";
    eye.card = "FOVE Eye Camera";
    api.add(other);
    api.add(eye);
    std::unique_ptr<V4l2Camera> camera = openCamera(api, optionsFor("fove eye"));
    ASSERT_NE(camera, nullptr);
    EXPECT_EQ(camera->device().path, "/dev/video2");
    Result<std::unique_ptr<V4l2Camera>> missing = V4l2Camera::open(api, optionsFor("PS3 Eye"));
    ASSERT_FALSE(missing.ok());
    EXPECT_NE(missing.error().message.find("Integrated Webcam"), std::string::npos) << missing.error().message;
}

TEST(V4l2Camera, DeliversGrayEyeFramesFromAGreyCamera) {
    ScriptedV4l2 api;
    ScriptedCamera c;
    c.card = "Scripted IR Camera";
    c.formats = {{V4L2_PIX_FMT_YUYV, "YUYV", false, {{320, 240, {30}}}},
                 {V4L2_PIX_FMT_GREY, "GREY", false, {{320, 240, {60, 30}}}}};
    c.payload = testPatternPayload();
    api.add(c);
    std::unique_ptr<V4l2Camera> camera = openCamera(api, optionsFor("/dev/video0", eyeCameraRequest()));
    ASSERT_NE(camera, nullptr);
    EXPECT_EQ(fourccName(camera->mode().fourcc), "GREY");
    EXPECT_DOUBLE_EQ(camera->mode().fps, 60);
    Frame frame;
    ASSERT_EQ(nextEvent(*camera, frame), SourceEvent::Frame);
    EXPECT_EQ(frame.format, PixelFormat::Gray8);
    EXPECT_EQ(frame.rowBytes, 320u);
    EXPECT_EQ(frame.pixels, encodeGrey(testPattern(0, 320, 240), 320, 240));
}

TEST(V4l2Camera, PacedCameraDeliversAtItsFrameRate) {
    ScriptedV4l2 api;
    ScriptedCamera c = mouthCamera();
    c.paced = true;
    api.add(c);
    CameraOptions options = optionsFor("/dev/video0");
    options.request.fps = 60;
    std::unique_ptr<V4l2Camera> camera = openCamera(api, options);
    ASSERT_NE(camera, nullptr);
    Frame frame;
    std::int64_t first = 0;
    for (int i = 0; i < 6; ++i) {
        ASSERT_EQ(nextEvent(*camera, frame), SourceEvent::Frame);
        if (i == 0) {
            first = frame.timeNs;
        }
    }
    // The timestamps are the driver's: five frame periods apart, whenever next() was called.
    EXPECT_NEAR(static_cast<double>(frame.timeNs - first), 5 * 1e9 / 60, 1e3);
}

} // namespace
} // namespace vkface::capture
