#include "live/stats.hpp"
#include "live/weights.hpp"
#include "tests/live/session_fixture.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace vkface::live {
namespace {

// Known predictions against known truth: the overall mean and each group's, by hand.
TEST(ErrorAccumulator, MeansOverFramesShapesAndGroups) {
    ErrorAccumulator acc;
    RigWeights truth{}, predicted{};
    // Frame 1: every shape off by 0.1. Frame 2: the eye shapes off by 0.5, the rest exact.
    for (std::size_t i = 0; i < rig::kShapeCount; ++i) {
        truth[i] = 0.5f;
        predicted[i] = 0.6f;
    }
    acc.add(predicted, truth);
    predicted = truth;
    for (std::size_t i = rig::kLowerFaceCount; i < rig::kShapeCount; ++i) {
        predicted[i] = 0.0f;
    }
    acc.add(predicted, truth);
    const ErrorSummary e = acc.summary();
    EXPECT_EQ(e.frames, 2u);
    const double eye = (0.1 + 0.5) / 2;
    const double rest = 0.1 / 2;
    EXPECT_NEAR(e.group[std::size_t(rig::Group::Eye)], eye, 1e-6);
    EXPECT_NEAR(e.group[std::size_t(rig::Group::Speech)], rest, 1e-6);
    EXPECT_NEAR(e.group[std::size_t(rig::Group::Tongue)], rest, 1e-6);
    EXPECT_NEAR(e.group[std::size_t(rig::Group::FacsMouth)], rest, 1e-6);
    EXPECT_NEAR(e.overall, (rest * double(rig::kLowerFaceCount) + eye * double(rig::kEyeCount)) / 57.0, 1e-6);
    EXPECT_NE(describeError(e).find("tongue"), std::string::npos);
}

TEST(LatencySamples, NearestRankMedianAndP95) {
    LatencySamples s;
    for (int i = 100; i >= 1; --i) {
        s.add(std::int64_t(i) * 1'000'000); // 1..100 ms, out of order
    }
    const LatencySummary l = s.summary();
    EXPECT_EQ(l.count, 100u);
    EXPECT_DOUBLE_EQ(l.medianMs, 50.0);
    EXPECT_DOUBLE_EQ(l.p95Ms, 95.0);
    EXPECT_DOUBLE_EQ(l.maxMs, 100.0);
    EXPECT_EQ(s.recent().count, 100u);
    s.add(7'000'000);
    EXPECT_EQ(s.recent().count, 1u); // only what came since
}

// The CSV is in the labels format the renderer reads, and appears under its name only when closed.
TEST(WeightCsvWriter, WritesTheLabelsFormatAtomically) {
    testing::TempDir dir;
    const auto path = dir / "w.csv";
    auto writer = WeightCsvWriter::create(path);
    ASSERT_TRUE(writer) << writer.error().message;
    for (std::uint64_t f = 0; f < 3; ++f) {
        WeightRecord r;
        r.frame = f;
        r.time = double(f) / 30;
        r.weights[0] = 0.25f * float(f);
        r.weights[56] = 1.0f;
        r.neutral = f == 1;
        ASSERT_TRUE((*writer)->write(r));
    }
    EXPECT_FALSE(std::filesystem::exists(path));
    ASSERT_TRUE((*writer)->close());
    auto rows = testing::readWeightRows(path);
    ASSERT_TRUE(rows) << rows.error().message;
    ASSERT_EQ(rows->size(), 3u);
    EXPECT_EQ((*rows)[2].frame, 2);
    EXPECT_NEAR((*rows)[2].time, 2.0 / 30, 1e-6);
    EXPECT_FLOAT_EQ((*rows)[2].weights[0], 0.5f);
    EXPECT_FLOAT_EQ((*rows)[0].weights[56], 1.0f);
    EXPECT_TRUE((*rows)[1].neutral);
    EXPECT_FALSE((*rows)[2].neutral);
}

TEST(WeightCsvWriter, AnUnclosedWriterLeavesNoFile) {
    testing::TempDir dir;
    {
        auto writer = WeightCsvWriter::create(dir / "w.csv");
        ASSERT_TRUE(writer);
        ASSERT_TRUE((*writer)->write(WeightRecord{}));
    }
    EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
    auto bad = WeightCsvWriter::create(dir / "no" / "such" / "w.csv");
    ASSERT_FALSE(bad);
    EXPECT_NE(bad.error().message.find("does its folder exist"), std::string::npos);
}

} // namespace
} // namespace vkface::live
