#include "engine/ops/augment.hpp"
#include "engine/ops/preprocess.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/ops_harness.hpp"
#include "tests/support/reference.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <numbers>
#include <random>

namespace vkface {
namespace {

using ops::Augment;
using ops::AugmentConfig;
using ops::AugmentParams;
using ops::PixelFormat;

// The augmentation from its definition (augment.hpp), in double precision and derived independently of the
// op's item record: output pixel o -> centre + R(rotation) (scale * field / out) (o + 1/2 - out / 2), in
// pixel-index coordinates, clamped into the clip rect; every clip-rect pixel near it weighted by the triangles
// along the turned output axes. The noise is the kernels' own definition (augmentNoise), the same numbers.
std::vector<double> augmentReference(const AugmentConfig& c, std::span<const std::uint8_t> frames, std::uint32_t frame,
                                     const AugmentParams& p) {
    const int channels = c.format == PixelFormat::Gray8 ? 1 : 3;
    const double fw = c.field.width, fh = c.field.height;
    const double kx = p.scale * fw / c.outWidth, ky = p.scale * fh / c.outHeight;
    const double supX = std::max(kx, 1.0), supY = std::max(ky, 1.0);
    const double cs = std::cos(double(p.rotation)), sn = std::sin(double(p.rotation));
    const double cx = c.field.x + fw / 2 + p.shiftX * fw, cy = c.field.y + fh / 2 + p.shiftY * fh;
    const ops::Crop clip = p.withinField ? c.field : ops::Crop{0, 0, c.frameWidth, c.frameHeight};
    const double lx = clip.x, ly = clip.y, hx = clip.x + clip.width - 1.0, hy = clip.y + clip.height - 1.0;
    const std::size_t plane = std::size_t(c.outWidth) * c.outHeight;
    const std::uint8_t* bytes = frames.data() + std::size_t(frame) * c.frameWidth * c.frameHeight * channels;
    const std::uint32_t key = kernels::augmentHash(p.seed);
    const int reach = static_cast<int>(std::ceil(supX + supY)) + 1;
    std::vector<double> out(plane * channels);
    for (std::uint32_t oy = 0; oy < c.outHeight; ++oy) {
        for (std::uint32_t ox = 0; ox < c.outWidth; ++ox) {
            const double ux = (ox + 0.5 - c.outWidth / 2.0) * kx, uy = (oy + 0.5 - c.outHeight / 2.0) * ky;
            const double px = std::clamp(cx + cs * ux - sn * uy - 0.5, lx, hx);
            const double py = std::clamp(cy + sn * ux + cs * uy - 0.5, ly, hy);
            double sum[3] = {0, 0, 0}, total = 0;
            for (int y = std::max(int(ly), int(py) - reach); y <= std::min(int(hy), int(py) + reach); ++y) {
                for (int x = std::max(int(lx), int(px) - reach); x <= std::min(int(hx), int(px) + reach); ++x) {
                    const double dx = x - px, dy = y - py;
                    const double u = cs * dx + sn * dy, v = -sn * dx + cs * dy;
                    const double w = std::max(0.0, 1 - std::abs(u) / supX) * std::max(0.0, 1 - std::abs(v) / supY);
                    for (int k = 0; k < channels; ++k) {
                        sum[k] += w * bytes[(std::size_t(y) * c.frameWidth + x) * channels + k];
                    }
                    total += w;
                }
            }
            const std::size_t i = std::size_t(oy) * c.outWidth + ox;
            for (int k = 0; k < channels; ++k) {
                const double noise =
                    p.noise == 0 ? 0.0 : p.noise * double(kernels::augmentNoise(key, std::uint32_t(k * plane + i)));
                const double v = (sum[k] / total / 255.0 - 0.5) * p.contrast + 0.5 + p.brightness + noise;
                out[k * plane + i] = std::clamp(v, 0.0, 1.0);
            }
        }
    }
    return out;
}

// `count` frames of smooth structure plus noise (so resampling errors show), back to back.
std::vector<std::uint8_t> makeFrames(const AugmentConfig& c, std::uint32_t count, std::uint32_t seed) {
    const std::uint32_t channels = c.format == PixelFormat::Gray8 ? 1 : 3;
    std::vector<std::uint8_t> bytes(std::size_t(count) * c.frameWidth * c.frameHeight * channels);
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> noise(-20, 20);
    for (std::size_t j = 0; j < bytes.size(); ++j) {
        const std::size_t px = j / channels, k = j % channels;
        const double x = double(px % c.frameWidth), y = double(px / c.frameWidth % c.frameHeight);
        const double f = double(px / (std::size_t(c.frameWidth) * c.frameHeight));
        const int v = int(127 + 90 * std::sin(0.21 * x * (k + 1) + 0.13 * y + f)) + noise(rng);
        bytes[j] = static_cast<std::uint8_t>(std::clamp(v, 0, 255));
    }
    return bytes;
}

// The frames in a device buffer whose size is whole 32-bit words.
Buffer frameBuffer(DeviceContext& device, std::span<const std::uint8_t> frames) {
    std::vector<std::uint8_t> padded(frames.begin(), frames.end());
    padded.resize((padded.size() + 3) / 4 * 4, 0);
    auto buffer = Buffer::create(device, padded.size(), kStorageUsage, MemoryUse::Device, "frames");
    EXPECT_TRUE(buffer) << buffer.error().message;
    EXPECT_TRUE(uploadBytes(device, *buffer, 0, std::as_bytes(std::span(padded))));
    return std::move(buffer).value();
}

// Runs one dispatch of `outputs` outputs of `batch` items each; output k's items as vectors.
std::vector<std::vector<float>> runAugment(DeviceContext& device, const AugmentConfig& c,
                                           std::span<const std::uint8_t> frames, std::span<const std::uint32_t> index,
                                           std::span<const AugmentParams> params, std::uint32_t batch,
                                           std::uint32_t outputs) {
    auto op = Augment::create(device, c, "augment");
    EXPECT_TRUE(op) << op.error().message;
    auto set = op->setItems(index, params);
    EXPECT_TRUE(set) << set.error().message;
    const Buffer buffer = frameBuffer(device, frames);
    // Output 0 sits inside a larger tensor (items 1 .. batch), so its view has an offset and the items around
    // it must stay poisoned; output 1, where there is one, is a tensor of its own.
    Tensor first = testing::makePoisoned(device, op->outputShape(batch + 2));
    Tensor second = testing::makePoisoned(device, op->outputShape(batch));
    std::vector<TensorView> views{first.view().items(1, batch)};
    if (outputs > 1) {
        views.push_back(second.view());
    }
    EXPECT_TRUE(testing::runRecorded(
        device, [&](Recorder& r) { op->record(r, buffer.handle(), buffer.allocatedSize(), views); }));
    const std::vector<float> a = testing::download(first);
    const std::size_t item = op->outputShape(1).elements();
    for (std::size_t j = 0; j < item; ++j) {
        EXPECT_TRUE(std::isnan(a[j]) && std::isnan(a[a.size() - 1 - j])) << "an item outside the output was written";
    }
    std::vector<std::vector<float>> result{std::vector<float>(a.begin() + item, a.end() - item)};
    if (outputs > 1) {
        result.push_back(testing::download(second));
    }
    return result;
}

// Values in [0, 1]: error judged against the full range.
testing::Reference asReference(std::vector<double> values) {
    testing::Reference r;
    r.magnitude.assign(values.size(), 1.0);
    r.value = std::move(values);
    return r;
}

class AugmentTest : public testing::DeviceTest {};

TEST_F(AugmentTest, MatchesReferenceOnRandomShapesAndParameters) {
    std::mt19937_64 rng(2026);
    std::uniform_int_distribution<std::uint32_t> size(9, 41);
    for (int round = 0; round < 6; ++round) {
        AugmentConfig c;
        c.format = round % 2 ? PixelFormat::Gray8 : PixelFormat::Rgb8;
        c.texelFrames = round % 3 != 1; // both readings of the frames, gray and colour
        c.frameWidth = size(rng) + 6, c.frameHeight = size(rng) + 4;
        c.field = {.x = 3, .y = 2, .width = c.frameWidth - 5, .height = c.frameHeight - 3};
        // Downscales and, every third round, an enlargement along one axis.
        c.outWidth = round % 3 == 2 ? c.field.width + 7 : std::max(3u, c.field.width * 2 / 3 - 1);
        c.outHeight = std::max(3u, c.field.height / 2 + 1);
        const std::uint32_t batch = 1 + round % 3, outputs = 1 + (round + 1) % 2, frameCount = 5;
        // Wider than training's ranges, so that sample centres leave the frame and get clamped.
        const auto params = ops::drawAugment(
            rng, batch, outputs,
            {.shift = 0.3f, .rotation = 0.6f, .scale = 0.4f, .brightness = 0.3f, .contrast = 0.6f, .noise = 0.1f});
        std::vector<AugmentParams> items(params);
        items[0].withinField = round % 2 == 0;
        std::vector<std::uint32_t> index;
        for (std::size_t i = 0; i < items.size(); ++i) {
            index.push_back(static_cast<std::uint32_t>(rng() % frameCount));
        }
        const auto frames = makeFrames(c, frameCount, static_cast<std::uint32_t>(round));
        const auto got = runAugment(device(), c, frames, index, items, batch, outputs);
        for (std::uint32_t k = 0; k < outputs; ++k) {
            std::vector<double> want;
            for (std::uint32_t n = 0; n < batch; ++n) {
                const auto one = augmentReference(c, frames, index[k * batch + n], items[k * batch + n]);
                want.insert(want.end(), one.begin(), one.end());
            }
            SCOPED_TRACE(fmt::format("round {}: {}x{} frames ({}), field {}x{}, output {} of {}x{}", round,
                                     c.frameWidth, c.frameHeight, c.texelFrames ? "texels" : "storage", c.field.width,
                                     c.field.height, k, c.outWidth, c.outHeight));
            const testing::Reference ref = asReference(std::move(want));
            EXPECT_MATCHES_REFERENCE(got[k], ref, 1e-5);
        }
    }
}

// Identity parameters on the dataset's layout give ops::Preprocess's antialiased network input of the field
// crop: what face::FaceModel feeds the networks live.
TEST_F(AugmentTest, IdentityMatchesPreprocessOfTheField) {
    for (const PixelFormat format : {PixelFormat::Rgb8, PixelFormat::Gray8}) {
        for (const auto& [w, h] : {std::pair{65u, 58u}, std::pair{33u, 29u}}) {
            AugmentConfig c{.format = format, .outWidth = w, .outHeight = h};
            const auto frames = makeFrames(c, 2, 7);
            const std::vector<std::uint32_t> index{1};
            const std::vector<AugmentParams> identity{AugmentParams{}};
            const auto got = runAugment(device(), c, frames, index, identity, 1, 1)[0];

            auto pre = ops::Preprocess::create(device(),
                                               {.format = format,
                                                .outWidth = w,
                                                .outHeight = h,
                                                .outChannels = format == PixelFormat::Gray8 ? 1u : 3u,
                                                .antialias = true},
                                               "preprocess");
            ASSERT_TRUE(pre) << pre.error().message;
            const Buffer buffer = frameBuffer(device(), frames);
            const ops::FrameLayout layout{.format = format,
                                          .width = c.frameWidth,
                                          .height = c.frameHeight,
                                          .byteOffset = static_cast<std::uint32_t>(frames.size() / 2)};
            ASSERT_TRUE(pre->check(layout, c.field, buffer.size()));
            Tensor out = testing::makePoisoned(device(), pre->outputShape());
            ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) {
                pre->record(r, buffer.handle(), layout, c.field, {}, out.view(), buffer.allocatedSize());
            }));
            const std::vector<float> want = testing::download(out);
            ASSERT_EQ(got.size(), want.size());
            double worst = 0;
            for (std::size_t i = 0; i < want.size(); ++i) {
                worst = std::max(worst, double(std::abs(got[i] - want[i])));
            }
            EXPECT_LE(worst, 5e-6) << w << "x" << h << (format == PixelFormat::Gray8 ? " gray" : " RGB");
        }
    }
}

// Pearson correlation of two equally long sequences.
double correlation(std::span<const float> a, std::span<const float> b) {
    double ma = 0, mb = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        ma += a[i], mb += b[i];
    }
    ma /= double(a.size()), mb /= double(b.size());
    double ab = 0, aa = 0, bb = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        ab += (a[i] - ma) * (b[i] - mb), aa += (a[i] - ma) * (a[i] - ma), bb += (b[i] - mb) * (b[i] - mb);
    }
    return ab / std::sqrt(aa * bb);
}

// A training augmentation never mirrors: a pattern that differs from its mirror image (a bright blob in the
// upper left, a ramp across) keeps its handedness under every draw of the default ranges.
TEST_F(AugmentTest, DrawnAugmentationsNeverFlip) {
    AugmentConfig c{.format = PixelFormat::Gray8, .outWidth = 33, .outHeight = 29};
    std::vector<std::uint8_t> frame(std::size_t(c.frameWidth) * c.frameHeight);
    for (std::uint32_t y = 0; y < c.frameHeight; ++y) {
        for (std::uint32_t x = 0; x < c.frameWidth; ++x) {
            const double blob = 150 * std::exp(-((x - 30.0) * (x - 30.0) + (y - 25.0) * (y - 25.0)) / 200.0);
            frame[y * c.frameWidth + x] = static_cast<std::uint8_t>(40 + x + blob);
        }
    }
    const std::uint32_t samples = 24;
    std::mt19937_64 rng(5);
    std::vector<AugmentParams> items = ops::drawAugment(rng, samples, 1);
    items.push_back(AugmentParams{});
    const std::vector<std::uint32_t> index(items.size(), 0);
    auto op = Augment::create(device(), c, "augment");
    ASSERT_TRUE(op) << op.error().message;
    ASSERT_TRUE(op->setItems(index, items));
    const Buffer buffer = frameBuffer(device(), frame);
    Tensor out = testing::makePoisoned(device(), op->outputShape(samples + 1));
    const TensorView view = out.view();
    ASSERT_TRUE(testing::runRecorded(
        device(), [&](Recorder& r) { op->record(r, buffer.handle(), buffer.allocatedSize(), std::span(&view, 1)); }));
    const std::vector<float> all = testing::download(out);
    const std::size_t n = std::size_t(c.outWidth) * c.outHeight;
    const std::span<const float> identity(all.data() + samples * n, n);
    std::vector<float> mirror(n);
    for (std::uint32_t y = 0; y < c.outHeight; ++y) {
        for (std::uint32_t x = 0; x < c.outWidth; ++x) {
            mirror[y * c.outWidth + x] = identity[y * c.outWidth + (c.outWidth - 1 - x)];
        }
    }
    ASSERT_LT(correlation(identity, mirror), 0.3) << "the pattern must differ from its mirror image";
    for (std::uint32_t s = 0; s < samples; ++s) {
        const std::span<const float> item(all.data() + s * n, n);
        const double same = correlation(item, identity), flipped = correlation(item, mirror);
        EXPECT_GT(same, 0.8) << "sample " << s;
        EXPECT_GT(same, flipped + 0.4) << "sample " << s << " looks mirrored";
    }
}

// The noise has the stated spread, is the same for the same seed and differs between seeds.
TEST_F(AugmentTest, NoiseIsReproducibleWithTheStatedSpread) {
    AugmentConfig c{.format = PixelFormat::Rgb8, .outWidth = 65, .outHeight = 58};
    const std::vector<std::uint8_t> grey(std::size_t(c.frameWidth) * c.frameHeight * 3, 128);
    AugmentParams p;
    p.noise = 0.05f;
    p.seed = 11;
    AugmentParams other = p;
    other.seed = 12;
    const std::vector<AugmentParams> items{p, p, other};
    const std::vector<std::uint32_t> index{0, 0, 0};
    const auto got = runAugment(device(), c, grey, index, items, 3, 1)[0];
    const std::size_t n = got.size() / 3;
    double mean = 0, square = 0, differ = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const double d = got[i] - 128.0 / 255.0;
        mean += d, square += d * d;
        EXPECT_EQ(got[i], got[n + i]) << "element " << i << ": the same seed gave other noise";
        differ += got[i] != got[2 * n + i];
    }
    mean /= double(n);
    const double sd = std::sqrt(square / double(n) - mean * mean);
    EXPECT_NEAR(mean, 0.0, 0.002);
    EXPECT_NEAR(sd, 0.05, 0.0025);
    EXPECT_GT(differ, 0.99 * double(n)) << "another seed must give other noise";
}

TEST(AugmentDraw, StaysWithinItsRangesAndSharesGeometryWithinASample) {
    const ops::AugmentRanges ranges;
    std::mt19937_64 rng(9), again(9);
    const std::uint32_t samples = 500;
    const auto items = ops::drawAugment(rng, samples, 2, ranges);
    ASSERT_EQ(items.size(), 2u * samples);
    EXPECT_EQ(ops::drawAugment(again, samples, 2, ranges)[777].seed, items[777].seed) << "not reproducible";
    float widest[4] = {0, 0, 0, 0};
    for (std::uint32_t s = 0; s < samples; ++s) {
        const AugmentParams &a = items[s], &b = items[samples + s];
        EXPECT_FALSE(a.withinField);
        EXPECT_EQ(a.shiftX, b.shiftX);
        EXPECT_EQ(a.shiftY, b.shiftY);
        EXPECT_EQ(a.rotation, b.rotation);
        EXPECT_EQ(a.scale, b.scale);
        EXPECT_EQ(a.brightness, b.brightness);
        EXPECT_EQ(a.contrast, b.contrast);
        EXPECT_NE(a.seed, b.seed) << "two frames of a sample share their noise";
        EXPECT_LE(std::abs(a.shiftX), ranges.shift);
        EXPECT_LE(std::abs(a.rotation), ranges.rotation);
        EXPECT_LE(a.scale, 1 + ranges.scale + 1e-6f);
        EXPECT_GE(a.scale, 1 / (1 + ranges.scale) - 1e-6f);
        EXPECT_LE(std::abs(a.brightness), ranges.brightness);
        EXPECT_LE(std::abs(a.contrast - 1), ranges.contrast + 1e-6f);
        EXPECT_GE(a.noise, 0.0f);
        EXPECT_LE(a.noise, ranges.noise);
        widest[0] = std::max(widest[0], std::abs(a.shiftX) / ranges.shift);
        widest[1] = std::max(widest[1], std::abs(a.rotation) / ranges.rotation);
        widest[2] = std::max(widest[2], std::abs(std::log(a.scale)) / std::log1p(ranges.scale));
        widest[3] = std::max(widest[3], a.noise / ranges.noise);
    }
    for (const float w : widest) {
        EXPECT_GT(w, 0.95f) << "the draws do not cover their range";
    }
}

TEST_F(AugmentTest, BadConfigurationsAndItemsAreErrors) {
    AugmentConfig c;
    c.field = {.x = 20, .y = 6, .width = 80, .height = 60};
    auto outside = Augment::create(device(), c, "augment");
    ASSERT_FALSE(outside);
    EXPECT_NE(outside.error().message.find("does not lie inside"), std::string::npos) << outside.error().message;
    c = AugmentConfig{.format = PixelFormat::Bgr8};
    EXPECT_FALSE(Augment::create(device(), c, "augment"));

    auto op = Augment::create(device(), AugmentConfig{.maxItems = 2}, "augment");
    ASSERT_TRUE(op) << op.error().message;
    const std::vector<std::uint32_t> frames{0, 1, 2};
    const std::vector<AugmentParams> three(3);
    auto tooMany = op->setItems(frames, three);
    ASSERT_FALSE(tooMany);
    EXPECT_NE(tooMany.error().message.find("at most 2"), std::string::npos) << tooMany.error().message;
    EXPECT_FALSE(op->setItems(std::span(frames).first(1), std::span(three).first(2)));
    AugmentParams bad;
    bad.scale = 0;
    auto zero = op->setItems(std::span(frames).first(1), std::span(&bad, 1));
    ASSERT_FALSE(zero);
    EXPECT_NE(zero.error().message.find("scale above 0"), std::string::npos) << zero.error().message;
    bad = {};
    bad.rotation = std::numeric_limits<float>::quiet_NaN();
    EXPECT_FALSE(op->setItems(std::span(frames).first(1), std::span(&bad, 1)));
    const std::uint32_t far = static_cast<std::uint32_t>(device().limits().maxStorageBufferRange / op->frameBytes());
    auto past = op->setItems(std::span(&far, 1), std::span(three).first(1));
    ASSERT_FALSE(past);
    EXPECT_NE(past.error().message.find("one binding"), std::string::npos) << past.error().message;
}

} // namespace
} // namespace vkface
