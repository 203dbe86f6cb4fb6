#include "capture/camera_payloads.hpp"
#include "capture/pixel_convert.hpp"
#include "kernels/config.h"

#include <cmath>
#include <gtest/gtest.h>
#include <linux/videodev2.h>

namespace vkface::capture {
namespace {

static_assert(static_cast<std::uint32_t>(PixelFormat::Gray8) == VKFACE_PIXELS_GRAY8);
static_assert(static_cast<std::uint32_t>(PixelFormat::Rgb8) == VKFACE_PIXELS_RGB8);
static_assert(static_cast<std::uint32_t>(PixelFormat::Bgr8) == VKFACE_PIXELS_BGR8);
static_assert(static_cast<std::uint32_t>(PixelFormat::Rgba8) == VKFACE_PIXELS_RGBA8);
static_assert(static_cast<std::uint32_t>(PixelFormat::Bgra8) == VKFACE_PIXELS_BGRA8);

constexpr std::uint32_t kWidth = 38; // odd shapes, though even where YUV 4:2:2 needs it
constexpr std::uint32_t kHeight = 26;

// The mean absolute difference between a converted frame and the RGB pattern, channel by channel in the
// frame's own order (gray is compared with the pattern's BT.601 luma); alpha must be opaque.
double meanError(const Frame& frame, const std::vector<std::uint8_t>& rgb) {
    double sum = 0;
    double count = 0;
    const std::uint32_t channels = bytesPerPixel(frame.format);
    for (std::uint32_t y = 0; y < frame.height; ++y) {
        for (std::uint32_t x = 0; x < frame.width; ++x) {
            const std::uint8_t* want = &rgb[(static_cast<std::size_t>(y) * frame.width + x) * 3];
            const std::uint8_t* got = &frame.row(y)[x * channels];
            if (frame.format == PixelFormat::Gray8) {
                const double luma = 0.299 * want[0] + 0.587 * want[1] + 0.114 * want[2];
                sum += std::abs(got[0] - luma);
                count += 1;
                continue;
            }
            const bool bgr = frame.format == PixelFormat::Bgr8 || frame.format == PixelFormat::Bgra8;
            for (int c = 0; c < 3; ++c) {
                sum += std::abs(static_cast<double>(got[c]) - want[bgr ? 2 - c : c]);
                count += 1;
            }
            if (channels == 4 && got[3] != 255) {
                return 1e9;
            }
        }
    }
    return sum / count;
}

struct Input {
    std::uint32_t fourcc;
    std::vector<std::uint8_t> bytes;
    double tolerance;
};

TEST(PixelConvert, TurnsEveryCameraFormatIntoEveryEngineFormat) {
    const std::vector<std::uint8_t> rgb = testPattern(3, kWidth, kHeight);
    std::vector<std::uint8_t> bgr = rgb;
    for (std::size_t i = 0; i < bgr.size(); i += 3) {
        std::swap(bgr[i], bgr[i + 2]);
    }
    std::vector<std::uint8_t> uyvy = encodeYuyv(rgb, kWidth, kHeight);
    for (std::size_t i = 0; i < uyvy.size(); i += 2) {
        std::swap(uyvy[i], uyvy[i + 1]);
    }
    const Input inputs[] = {
        {V4L2_PIX_FMT_RGB24, rgb, 0.5},
        {V4L2_PIX_FMT_BGR24, bgr, 0.5},
        // The test encoder shares chroma over 2x2 pixels (through I420); the camera format over 2x1.
        {V4L2_PIX_FMT_YUYV, encodeYuyv(rgb, kWidth, kHeight), 8},
        {V4L2_PIX_FMT_UYVY, uyvy, 8},
        {V4L2_PIX_FMT_MJPEG, encodeMjpeg(rgb, kWidth, kHeight, 100), 2.5},
    };
    for (const Input& in : inputs) {
        for (PixelFormat out :
             {PixelFormat::Gray8, PixelFormat::Rgb8, PixelFormat::Bgr8, PixelFormat::Rgba8, PixelFormat::Bgra8}) {
            SCOPED_TRACE(std::to_string(in.fourcc) + " -> " + pixelFormatName(out));
            Frame frame;
            ASSERT_TRUE(convertPayload({in.fourcc, kWidth, kHeight, 0, in.bytes}, out, frame).ok());
            EXPECT_EQ(frame.width, kWidth);
            EXPECT_EQ(frame.height, kHeight);
            EXPECT_EQ(frame.format, out);
            EXPECT_EQ(frame.rowBytes, kWidth * bytesPerPixel(out));
            EXPECT_LE(meanError(frame, rgb), in.tolerance) << meanError(frame, rgb);
        }
    }
}

TEST(PixelConvert, GreyIsCopiedExactlyAndReplicatedIntoColour) {
    const std::vector<std::uint8_t> gray = encodeGrey(testPattern(1, kWidth, kHeight), kWidth, kHeight);
    Frame frame;
    ASSERT_TRUE(convertPayload({V4L2_PIX_FMT_GREY, kWidth, kHeight, 0, gray}, PixelFormat::Gray8, frame).ok());
    EXPECT_EQ(frame.pixels, gray);
    ASSERT_TRUE(convertPayload({V4L2_PIX_FMT_GREY, kWidth, kHeight, 0, gray}, PixelFormat::Rgb8, frame).ok());
    for (std::size_t i = 0; i < gray.size(); ++i) {
        ASSERT_EQ(frame.pixels[i * 3], gray[i]);
        ASSERT_EQ(frame.pixels[i * 3 + 2], gray[i]);
    }
}

TEST(PixelConvert, HonoursTheDriversRowStride) {
    const std::vector<std::uint8_t> rgb = testPattern(2, kWidth, kHeight);
    const std::vector<std::uint8_t> packed = encodeYuyv(rgb, kWidth, kHeight);
    const std::uint32_t stride = kWidth * 2 + 20; // drivers pad rows to their alignment
    std::vector<std::uint8_t> padded(static_cast<std::size_t>(stride) * kHeight, 0xee);
    for (std::uint32_t y = 0; y < kHeight; ++y) {
        std::copy_n(&packed[y * kWidth * 2], kWidth * 2, &padded[y * stride]);
    }
    Frame fromPacked;
    Frame fromPadded;
    ASSERT_TRUE(convertPayload({V4L2_PIX_FMT_YUYV, kWidth, kHeight, 0, packed}, PixelFormat::Rgb8, fromPacked).ok());
    ASSERT_TRUE(
        convertPayload({V4L2_PIX_FMT_YUYV, kWidth, kHeight, stride, padded}, PixelFormat::Rgb8, fromPadded).ok());
    EXPECT_EQ(fromPacked.pixels, fromPadded.pixels);
}

TEST(PixelConvert, RefusesShortAndUndecodableFrames) {
    const std::vector<std::uint8_t> rgb = testPattern(0, kWidth, kHeight);
    std::vector<std::uint8_t> yuyv = encodeYuyv(rgb, kWidth, kHeight);
    yuyv.resize(yuyv.size() - 1);
    Frame frame;
    Result<void> shortFrame = convertPayload({V4L2_PIX_FMT_YUYV, kWidth, kHeight, 0, yuyv}, PixelFormat::Rgb8, frame);
    ASSERT_FALSE(shortFrame.ok());
    EXPECT_NE(shortFrame.error().message.find("short"), std::string::npos) << shortFrame.error().message;

    const std::vector<std::uint8_t> garbage(500, 0x42);
    EXPECT_FALSE(convertPayload({V4L2_PIX_FMT_MJPEG, kWidth, kHeight, 0, garbage}, PixelFormat::Rgb8, frame).ok());
    EXPECT_FALSE(convertPayload({V4L2_PIX_FMT_MJPEG, kWidth, kHeight, 0, {}}, PixelFormat::Rgb8, frame).ok());

    // A JPEG of another size than negotiated is refused, not delivered at the wrong shape.
    const std::vector<std::uint8_t> other = encodeMjpeg(testPattern(0, 16, 16), 16, 16);
    Result<void> wrongSize = convertPayload({V4L2_PIX_FMT_MJPEG, kWidth, kHeight, 0, other}, PixelFormat::Rgb8, frame);
    ASSERT_FALSE(wrongSize.ok());
    EXPECT_NE(wrongSize.error().message.find("16x16"), std::string::npos) << wrongSize.error().message;

    // A corrupt frame after a good one is not passed off as the good one.
    const std::vector<std::uint8_t> good = encodeMjpeg(rgb, kWidth, kHeight);
    ASSERT_TRUE(convertPayload({V4L2_PIX_FMT_MJPEG, kWidth, kHeight, 0, good}, PixelFormat::Rgb8, frame).ok());
    EXPECT_FALSE(convertPayload({V4L2_PIX_FMT_MJPEG, kWidth, kHeight, 0, garbage}, PixelFormat::Rgb8, frame).ok());
}

TEST(PixelFormats, HaveNamesAndSizes) {
    EXPECT_EQ(bytesPerPixel(PixelFormat::Gray8), 1u);
    EXPECT_EQ(bytesPerPixel(PixelFormat::Bgra8), 4u);
    EXPECT_EQ(parsePixelFormat("rgb8"), PixelFormat::Rgb8);
    EXPECT_EQ(parsePixelFormat("yuv"), std::nullopt);
    EXPECT_STREQ(pixelFormatName(PixelFormat::Gray8), "gray8");
}

} // namespace
} // namespace vkface::capture
