#include "tests/live/session_fixture.hpp"

#include "capture/session.hpp"
#include "live/device_fallback.hpp"
#include "rig/labels.hpp"
#include "tests/support/device_fixture.hpp"

#include <gtest/gtest.h>

namespace vkface::testing {

namespace {

constexpr std::uint32_t kMouthW = 80, kMouthH = 60, kEyeW = 40, kEyeH = 30;

capture::Frame pattern(std::uint32_t w, std::uint32_t h, capture::PixelFormat format, int index) {
    capture::Frame f;
    f.reshape(w, h, format);
    for (std::size_t i = 0; i < f.pixels.size(); ++i) {
        f.pixels[i] = std::uint8_t((i * 7 + std::size_t(index) * 31) & 0xff);
    }
    return f;
}

} // namespace

// A session of kMouthFrames mouth frames at 30 fps, twice as many eye frames at 60 fps, and IMU samples.
void recordLiveSession(const std::filesystem::path& folder, const SessionBreaks& breaks) {
    auto writer = capture::SessionWriter::create(folder, capture::SessionLayout()
                                                             .with(capture::StreamId::Mouth, "test mouth")
                                                             .with(capture::StreamId::Eye, "test eye")
                                                             .with(capture::StreamId::Imu, "test imu"));
    ASSERT_TRUE(writer) << writer.error().message;
    const std::int64_t start = 5'000'000'000;
    // Items at or after mouth frame `jumpAt`'s time move by the jump.
    auto at = [&](std::int64_t t) {
        return breaks.jumpAt >= 0 && t >= start + std::int64_t(breaks.jumpAt) * 33'333'333 ? t + breaks.jumpNs : t;
    };
    for (int i = 0; i < kMouthFrames; ++i) {
        capture::Frame m = pattern(kMouthW, kMouthH, capture::PixelFormat::Rgb8, i);
        m.timeNs = at(start + std::int64_t(i) * 33'333'333);
        if (i == breaks.mouthGapBefore) {
            ASSERT_TRUE((*writer)->writeGap(capture::StreamId::Mouth, m.timeNs - 1000));
        }
        m.sequence = std::uint64_t(i);
        ASSERT_TRUE((*writer)->writeFrame(capture::StreamId::Mouth, m));
    }
    for (int i = 0; i < 2 * kMouthFrames; ++i) {
        capture::Frame e = pattern(kEyeW, kEyeH, capture::PixelFormat::Gray8, i);
        e.timeNs = at(start + std::int64_t(i) * 33'333'333 / 2); // every other one at a mouth frame's time
        e.sequence = std::uint64_t(i);
        ASSERT_TRUE((*writer)->writeFrame(capture::StreamId::Eye, e));
    }
    for (int i = 0; i < 4 * kMouthFrames; ++i) {
        capture::ImuSample s;
        s.timeNs = at(start + std::int64_t(i) * 8'333'333);
        s.gyro = {0.0f, 0.5f, 0.0f};
        s.accel = {0.0f, 9.81f, 0.0f};
        ASSERT_TRUE((*writer)->writeImu(s));
    }
    ASSERT_TRUE((*writer)->finish("test"));
}

live::PipelineOptions livePipelineOptions() {
    live::PipelineOptions o;
    o.device = testDeviceOptions();
    o.device.deviceSelector = live::kLavapipeSelector;
    o.precision = Precision::Fp32;
    o.networks = [] { return face::buildFaceNetworks(face::smallConfig(), 5); };
    o.render.width = 64;
    o.render.height = 48;
    return o;
}

Result<std::vector<WeightRow>> readWeightRows(const std::filesystem::path& path) {
    VKFACE_ASSIGN(rig::LabelTable table, rig::readLabels(path));
    std::vector<WeightRow> rows;
    for (std::size_t r = 0; r < table.rows(); ++r) {
        rows.push_back({table.frames[r], table.times[r], table.rigWeights(r), table.neutral[r] >= 0.5f});
    }
    return rows;
}

} // namespace vkface::testing
