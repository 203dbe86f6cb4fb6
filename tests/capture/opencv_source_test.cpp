#include "capture/camera_payloads.hpp"
#include "capture/clock.hpp"
#include "capture/opencv_source.hpp"
#include "tests/capture/fakes.hpp"

#include <cmath>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

namespace vkface::capture {
namespace {

// Writes `count` frames of the test pattern as Motion-JPEG in AVI (OpenCV's built-in writer, always present).
void writeVideo(const std::filesystem::path& path, int count, double fps) {
    cv::VideoWriter writer(path.string(), cv::CAP_OPENCV_MJPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps,
                           cv::Size(80, 60));
    ASSERT_TRUE(writer.isOpened());
    for (int i = 0; i < count; ++i) {
        std::vector<std::uint8_t> rgb = testPattern(static_cast<std::uint64_t>(i), 80, 60);
        cv::Mat image(60, 80, CV_8UC3, rgb.data());
        cv::Mat bgr;
        cv::cvtColor(image, bgr, cv::COLOR_RGB2BGR);
        writer.write(bgr);
    }
}

TEST(OpenCvSource, ReadsAVideoFileToItsEnd) {
    testing::TempDir dir;
    writeVideo(dir / "clip.avi", 12, 30);
    const std::int64_t before = monotonicNs();
    Result<std::unique_ptr<OpenCvSource>> source =
        OpenCvSource::open({.input = (dir / "clip.avi").string(), .output = PixelFormat::Rgb8, .paced = false});
    ASSERT_TRUE(source.ok()) << source.error().message;
    EXPECT_DOUBLE_EQ((*source)->fps(), 30);
    Frame frame;
    std::vector<std::int64_t> times;
    for (int i = 0; i < 12; ++i) {
        ASSERT_EQ((*source)->next(frame).value(), SourceEvent::Frame);
        EXPECT_EQ(frame.sequence, static_cast<std::uint64_t>(i));
        EXPECT_EQ(frame.width, 80u);
        EXPECT_EQ(frame.format, PixelFormat::Rgb8);
        const std::vector<std::uint8_t> want = testPattern(static_cast<std::uint64_t>(i), 80, 60);
        double error = 0;
        for (std::size_t k = 0; k < want.size(); ++k) {
            error += std::abs(static_cast<double>(frame.pixels[k]) - want[k]);
        }
        EXPECT_LT(error / static_cast<double>(want.size()), 6.0) << "frame " << i;
        times.push_back(frame.timeNs);
    }
    EXPECT_EQ((*source)->next(frame).value(), SourceEvent::End);
    EXPECT_EQ((*source)->next(frame).value(), SourceEvent::End);
    // Stamped by their place in the file, on the session clock.
    EXPECT_GE(times[0], before);
    EXPECT_NEAR(static_cast<double>(times[11] - times[1]), 10 * 1e9 / 30, 1e6);
}

TEST(OpenCvSource, ConvertsToGrayForTheEyeNetwork) {
    testing::TempDir dir;
    writeVideo(dir / "clip.avi", 2, 60);
    Result<std::unique_ptr<OpenCvSource>> source =
        OpenCvSource::open({.input = (dir / "clip.avi").string(), .output = PixelFormat::Gray8, .paced = false});
    ASSERT_TRUE(source.ok());
    Frame frame;
    ASSERT_EQ((*source)->next(frame).value(), SourceEvent::Frame);
    EXPECT_EQ(frame.format, PixelFormat::Gray8);
    EXPECT_EQ(frame.rowBytes, 80u);
}

TEST(OpenCvSource, SaysWhatCannotBeOpened) {
    Result<std::unique_ptr<OpenCvSource>> missing = OpenCvSource::open({.input = "no/such/clip.mkv"});
    ASSERT_FALSE(missing.ok());
    EXPECT_NE(missing.error().message.find("no/such/clip.mkv"), std::string::npos);
    Result<std::unique_ptr<OpenCvSource>> badIndex = OpenCvSource::open({.input = "cv:first"});
    ASSERT_FALSE(badIndex.ok());
    EXPECT_NE(badIndex.error().message.find("camera index"), std::string::npos);
}

} // namespace
} // namespace vkface::capture
