#include "engine/ops/preprocess.hpp"
#include "tests/support/cpu_reference.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/ops_harness.hpp"

#include <algorithm>
#include <fmt/format.h>
#ifndef VKFACE_WITHOUT_OPENCV // the GPU bundle (cmake/Bundle.cmake) has no OpenCV
#include <opencv2/imgproc.hpp>
#endif
#include <random>

namespace vkface {
namespace {

using ops::Crop;
using ops::FrameLayout;
using ops::Normalization;
using ops::PixelFormat;
using ops::Preprocess;
using ops::PreprocessConfig;

struct Frame {
    FrameLayout layout;
    std::vector<std::uint8_t> bytes;
};

// A frame of smooth structure plus noise, so that interpolation errors would show.
Frame makeFrame(PixelFormat format, std::uint32_t w, std::uint32_t h, std::uint32_t padding, std::uint32_t offset,
                std::uint32_t seed) {
    Frame f;
    f.layout.format = format, f.layout.width = w, f.layout.height = h, f.layout.byteOffset = offset;
    f.layout.rowBytes = w * ops::bytesPerPixel(format) + padding;
    f.bytes.assign((offset + f.layout.bytes() + 3) / 4 * 4, 0);
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> noise(-20, 20);
    for (std::uint32_t y = 0; y < h; ++y) {
        for (std::uint32_t x = 0; x < w; ++x) {
            for (std::uint32_t c = 0; c < ops::bytesPerPixel(format); ++c) {
                const int v = int(127 + 100 * std::sin(0.07 * x * (c + 1) + 0.05 * y)) + noise(rng);
                f.bytes[offset + y * f.layout.rowBytes + x * ops::bytesPerPixel(format) + c] =
                    static_cast<std::uint8_t>(std::clamp(v, 0, 255));
            }
        }
    }
    return f;
}

// The frame buffer's size goes to the recording as given (0: its allocation, whole 16-byte texels).
std::vector<float> runPreprocess(DeviceContext& device, const PreprocessConfig& c, const Frame& f, const Crop& crop,
                                 const Normalization& norm, VkDeviceSize bufferBytes = 0) {
    auto op = Preprocess::create(device, c, "preprocess");
    EXPECT_TRUE(op) << op.error().message;
    auto frame = Buffer::create(device, f.bytes.size(), kStorageUsage, MemoryUse::Device, "frame");
    EXPECT_TRUE(frame);
    EXPECT_TRUE(uploadBytes(device, *frame, 0, std::as_bytes(std::span(f.bytes))));
    auto check = op->check(f.layout, crop, frame->size());
    EXPECT_TRUE(check) << check.error().message;
    auto out = testing::makePoisoned(device, op->outputShape());
    const VkDeviceSize told = bufferBytes ? bufferBytes : frame->allocatedSize();
    EXPECT_TRUE(testing::runRecorded(
        device, [&](Recorder& r) { op->record(r, frame->handle(), f.layout, crop, norm, out.view(), told); }));
    return testing::download(out);
}

struct PreCase {
    std::string name;
    PixelFormat format;
    std::uint32_t width, height, padding, offset;
    Crop crop;
    std::uint32_t outW, outH, outC;
    bool antialias;
    bool texelFrame = true; // false: the frame read as 32-bit words (the path for frames too large for a view)
    bool twoPass = true;    // false: an antialiased downscale in one pass
    std::uint32_t maxCropRows = 1080;
    std::uint32_t rowTaps = 0;    // the first of two passes unrolled to this many taps (where the crop needs no more)
    std::uint32_t columnTaps = 0; // the second likewise
    // The frame buffer's size told to the recording: 0, its allocation (whole 16-byte texels, so an unrolled
    // first pass through texel views reads 16 bytes a fetch); else the frame's end exactly (it reads words).
    bool exactBufferSize = false;
};

using PreprocessTest = testing::OpTest<PreCase>;

TEST_P(PreprocessTest, MatchesReference) {
    const PreCase& tc = config();
    const Frame f = makeFrame(tc.format, tc.width, tc.height, tc.padding, tc.offset, 101);
    const PreprocessConfig c{tc.format,     tc.outW,    tc.outH,        tc.outC,    tc.antialias,
                             tc.texelFrame, tc.twoPass, tc.maxCropRows, tc.rowTaps, tc.columnTaps};
    const Normalization norm{{0.485f, 0.456f, 0.406f}, {0.229f, 0.224f, 0.225f}};
    auto op = Preprocess::create(device(), c, "preprocess");
    ASSERT_TRUE(op) << op.error().message;
    const std::uint32_t cropRows = tc.crop.width ? tc.crop.height : tc.height;
    const bool downscale = (tc.crop.width ? tc.crop.width : tc.width) > tc.outW || cropRows > tc.outH;
    EXPECT_EQ(op->twoPasses(f.layout, tc.crop), tc.antialias && tc.twoPass && downscale && cropRows <= tc.maxCropRows)
        << "the case is meant to test that path";
    const std::uint32_t cropWidth = tc.crop.width ? tc.crop.width : tc.width;
    EXPECT_EQ(op->unrolledRows(f.layout, tc.crop),
              op->twoPasses(f.layout, tc.crop) && tc.rowTaps > 0 && ops::rowTapsFor(cropWidth, tc.outW) <= tc.rowTaps)
        << "the case is meant to test that path";
    EXPECT_EQ(op->unrolledColumns(f.layout, tc.crop), op->twoPasses(f.layout, tc.crop) && tc.columnTaps > 0 &&
                                                          ops::rowTapsFor(cropRows, tc.outH) <= tc.columnTaps)
        << "the case is meant to test that path";
    const VkDeviceSize exact = f.layout.byteOffset + f.layout.bytes();
    const VkDeviceSize told = tc.exactBufferSize ? exact : (f.bytes.size() + 15) / 16 * 16;
    if (tc.exactBufferSize) {
        ASSERT_NE(exact % 16, 0u) << "the case is meant to end short of a whole texel";
    }
    EXPECT_EQ(op->quadRows(f.layout, tc.crop, told, device()),
              op->unrolledRows(f.layout, tc.crop) && tc.texelFrame && (exact + 15) / 16 * 16 <= told)
        << "the case is meant to test that path";
    const auto y = runPreprocess(device(), c, f, tc.crop, norm, told);
    expectMatches({y, testing::preprocessReference(c, f.layout, tc.crop, norm, f.bytes), 1e-5});
}

std::vector<PreCase> cases() {
    std::vector<PreCase> v = {
        // The paper's two input scales from a 640x480 mouth frame and a 320x240 eye frame.
        {"mouth_65x58", PixelFormat::Rgb8, 640, 480, 0, 0, {}, 65, 58, 3, false},
        {"mouth_33x29_antialias", PixelFormat::Rgb8, 640, 480, 0, 0, {}, 33, 29, 3, true},
        {"eye_gray_65x58", PixelFormat::Gray8, 320, 240, 0, 0, {}, 65, 58, 1, true},
        // Odd frames: padded rows, an offset into the buffer, a crop, BGR and 4-channel layouts.
        {"bgr_crop_odd", PixelFormat::Bgr8, 97, 61, 3, 8, {5, 7, 81, 43}, 13, 17, 3, false},
        {"bgra_to_gray", PixelFormat::Bgra8, 45, 39, 4, 0, {3, 2, 40, 30}, 11, 9, 1, true},
        {"rgba_upscale", PixelFormat::Rgba8, 9, 7, 0, 4, {}, 31, 23, 3, true},
        {"gray_odd_crop", PixelFormat::Gray8, 101, 77, 1, 1, {10, 20, 57, 33}, 19, 11, 1, false},
        // The same read as words instead of texels.
        {"mouth_33x29_antialias_words", PixelFormat::Rgb8, 640, 480, 0, 0, {}, 33, 29, 3, true, false},
        {"bgr_crop_odd_words", PixelFormat::Bgr8, 97, 61, 3, 8, {5, 7, 81, 43}, 13, 17, 3, false, false},
        {"gray_odd_crop_words", PixelFormat::Gray8, 101, 77, 1, 1, {10, 20, 57, 33}, 19, 11, 1, true, false},
        // Antialiased downscales in one pass, and in one pass because the crop has more rows than the op keeps.
        {"mouth_33x29_antialias_one_pass", PixelFormat::Rgb8, 640, 480, 0, 0, {}, 33, 29, 3, true, true, false},
        {"eye_gray_65x58_one_pass_words", PixelFormat::Gray8, 320, 240, 0, 0, {}, 65, 58, 1, true, false, false},
        {"bgra_to_gray_one_pass", PixelFormat::Bgra8, 45, 39, 4, 0, {3, 2, 40, 30}, 11, 9, 1, true, true, false},
        {"bgr_crop_rows_past_the_buffer",
         PixelFormat::Bgr8,
         97,
         61,
         3,
         8,
         {5, 7, 81, 43},
         13,
         17,
         3,
         true,
         true,
         true,
         42},
        // Two passes from colour frames at odd byte offsets with padded rows: the first pass reads each row
        // through a sliding pair of 32-bit words that the pixels straddle.
        {"rgb_odd_offset_two_pass", PixelFormat::Rgb8, 97, 61, 3, 5, {5, 7, 81, 43}, 13, 17, 3, true},
        {"bgra_odd_offset_two_pass", PixelFormat::Bgra8, 45, 39, 2, 3, {3, 2, 40, 30}, 11, 9, 3, true},
        {"bgr_full_frame_two_pass", PixelFormat::Bgr8, 131, 17, 1, 2, {}, 9, 5, 3, true},
        // Two passes where only one axis shrinks, from an odd crop read as words.
        {"rgb_wide_crop_two_pass_words", PixelFormat::Rgb8, 83, 29, 2, 3, {4, 1, 77, 19}, 15, 23, 3, true, false},
    };
    // The first pass with its taps unrolled: as many as the crop needs (the paper's inputs), more (an odd crop
    // at an odd offset, read through words and through bytes), and too few (it takes the loop).
    const auto unrolled = [&](const std::string& base, const std::string& name, std::uint32_t extraTaps) {
        PreCase c = *std::find_if(v.begin(), v.end(), [&](const PreCase& x) { return x.name == base; });
        const std::uint32_t cropWidth = c.crop.width ? c.crop.width : c.width;
        c.name = name;
        c.rowTaps = ops::rowTapsFor(cropWidth, c.outW) + extraTaps;
        c.columnTaps = ops::rowTapsFor(c.crop.width ? c.crop.height : c.height, c.outH) + extraTaps;
        return c;
    };
    v.push_back(unrolled("mouth_33x29_antialias", "mouth_33x29_unrolled_rows", 0));
    v.push_back(unrolled("eye_gray_65x58", "eye_gray_65x58_unrolled_rows", 0));
    v.push_back(unrolled("rgb_odd_offset_two_pass", "rgb_odd_offset_unrolled_rows", 3));
    PreCase storage = unrolled("rgb_odd_offset_two_pass", "rgb_odd_offset_unrolled_rows_storage", 0);
    storage.texelFrame = false;
    v.push_back(storage);
    // The unrolled pass from 16-byte texels (the cases above) and from words, where the buffer ends with the
    // frame short of a whole texel: colour at odd offsets with padded rows, gray, four bytes a pixel.
    PreCase exact = unrolled("bgra_odd_offset_two_pass", "bgra_odd_offset_unrolled_rows_words", 0);
    exact.exactBufferSize = true;
    v.push_back(exact);
    v.push_back(unrolled("bgra_odd_offset_two_pass", "bgra_odd_offset_unrolled_rows", 0));
    v.push_back(unrolled("bgr_full_frame_two_pass", "bgr_full_frame_unrolled_rows", 1));
    PreCase gray = unrolled("gray_odd_crop", "gray_odd_crop_unrolled_rows", 2);
    gray.antialias = true;
    v.push_back(gray);
    // Rows shrunk while the columns grow (the second pass then interpolates between two rows).
    v.push_back(unrolled("rgb_wide_crop_two_pass_words", "rgb_wide_crop_unrolled", 0));
    PreCase tooFew = unrolled("bgra_odd_offset_two_pass", "bgra_too_few_row_taps", 0);
    tooFew.rowTaps -= 1;
    tooFew.columnTaps -= 1;
    v.push_back(tooFew);
    return v;
}

std::vector<testing::OpCase<PreCase>> opCases() {
    std::vector<testing::OpCase<PreCase>> v;
    for (const PreCase& c : cases()) {
        v.push_back({c.name, c});
    }
    return v;
}

VKFACE_OP_CASES(PreprocessTest, opCases(), Precision::Fp32);

class PreprocessChecks : public testing::DeviceTest {};

// A camera's two scales recorded together: both first passes between the same two barriers, then both second
// passes, with the outputs of the ops recorded one by one; an op given twice starts a new round.
TEST_F(PreprocessChecks, JobsShareBarriersAndMatchSeparateRecordings) {
    const Frame f = makeFrame(PixelFormat::Rgb8, 640, 480, 0, 0, 103);
    auto large = Preprocess::create(device(), {PixelFormat::Rgb8, 65, 58, 3, true, true, true, 1080, 24}, "large");
    auto small = Preprocess::create(device(), {PixelFormat::Rgb8, 33, 29, 3, true}, "small");
    auto bilinear = Preprocess::create(device(), {PixelFormat::Rgb8, 17, 13, 3, false}, "bilinear");
    ASSERT_TRUE(large && small && bilinear);
    auto frame = Buffer::create(device(), f.bytes.size(), kStorageUsage, MemoryUse::Device, "frame");
    ASSERT_TRUE(frame);
    ASSERT_TRUE(uploadBytes(device(), *frame, 0, std::as_bytes(std::span(f.bytes))));
    const Crop crop{};
    const Normalization norm{{0.5f, 0.4f, 0.3f}, {0.2f, 0.25f, 0.3f}};
    std::vector<Tensor> apart, together;
    for (const Preprocess* op : {&*large, &*small, &*bilinear, &*small}) {
        apart.push_back(std::move(testing::makePoisoned(device(), op->outputShape())));
        together.push_back(std::move(testing::makePoisoned(device(), op->outputShape())));
    }
    std::size_t barriers = 0, dispatches = 0;
    ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) {
        const Preprocess* ops[] = {&*large, &*small, &*bilinear, &*small};
        for (std::size_t i = 0; i < 4; ++i) {
            ops[i]->record(r, frame->handle(), f.layout, crop, norm, apart[i].view());
        }
        r.computeBarrier();
        const std::size_t barriersBefore = r.barrierCount(), dispatchesBefore = r.dispatchCount();
        std::vector<Preprocess::Job> jobs;
        for (std::size_t i = 0; i < 4; ++i) {
            jobs.push_back({ops[i], frame->handle(), f.layout, crop, norm, together[i].view()});
        }
        Preprocess::record(r, jobs);
        barriers = r.barrierCount() - barriersBefore, dispatches = r.dispatchCount() - dispatchesBefore;
    }));
    EXPECT_EQ(dispatches, 7u) << "two passes for each antialiased scale, one for the bilinear";
    EXPECT_EQ(barriers, 4u) << "two for large, small and bilinear together, two for small again";
    for (std::size_t i = 0; i < 4; ++i) {
        EXPECT_EQ(testing::download(together[i]), testing::download(apart[i])) << "job " << i;
    }
}

#ifndef VKFACE_WITHOUT_OPENCV
// OpenCV's resize on a float image is an independent implementation of the same bilinear sampling.
TEST_F(PreprocessChecks, BilinearAgreesWithOpenCV) {
    const Frame f = makeFrame(PixelFormat::Rgb8, 640, 480, 0, 0, 102);
    const Crop crop{100, 60, 400, 300};
    const PreprocessConfig c{PixelFormat::Rgb8, 65, 58, 3, false};
    const auto y = runPreprocess(device(), c, f, crop, Normalization{});
    cv::Mat image(480, 640, CV_8UC3, const_cast<std::uint8_t*>(f.bytes.data()));
    cv::Mat asFloat;
    image(cv::Rect(crop.x, crop.y, crop.width, crop.height)).convertTo(asFloat, CV_32FC3, 1.0 / 255.0);
    cv::Mat resized;
    cv::resize(asFloat, resized, cv::Size(65, 58), 0, 0, cv::INTER_LINEAR);
    double worst = 0;
    for (int yy = 0; yy < 58; ++yy) {
        for (int xx = 0; xx < 65; ++xx) {
            const cv::Vec3f v = resized.at<cv::Vec3f>(yy, xx);
            for (int k = 0; k < 3; ++k) {
                worst = std::max(worst, double(std::abs(v[k] - y[(k * 58 + yy) * 65 + xx])));
            }
        }
    }
    EXPECT_LT(worst, 1e-5) << "largest difference from cv::resize";
}
#endif

TEST_F(PreprocessChecks, CropOutsideTheFrameIsAnError) {
    auto op = Preprocess::create(device(), {PixelFormat::Rgb8, 8, 8, 3, false}, "pre");
    ASSERT_TRUE(op);
    FrameLayout f{PixelFormat::Rgb8, 64, 48, 0, 0};
    auto r = op->check(f, {40, 0, 30, 10}, 64 * 48 * 3);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("does not lie inside"), std::string::npos) << r.error().message;
    EXPECT_FALSE(op->check(f, {}, 100)) << "a buffer too small for the frame";
    EXPECT_FALSE(op->check({PixelFormat::Gray8, 64, 48, 0, 0}, {}, 1 << 20)) << "wrong pixel format";
    EXPECT_TRUE(op->check(f, {}, 64 * 48 * 3));
}

} // namespace
} // namespace vkface
