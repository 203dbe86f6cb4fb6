#include "synth/take.hpp"

#include "tests/support/temp_dir.hpp"
#include "tests/synth/synth_fixture.hpp"

#include <gtest/gtest.h>

#include <map>

namespace vkface::synth {
namespace {

class TakeTest : public vkface::testing::DeviceTest {};

// A performed expression goes through the headset into a dataset whose labels are the performance's own
// weights at each frame's time, with the identity, its split and the conditions described.
TEST_F(TakeTest, APerformanceBecomesASequenceLabelledWithItsOwnWeights) {
    const Identity identity = Identity::random(identitySeed(Split::HeldOut, 3));
    Script script;
    script.items.push_back({.kind = SegmentKind::Expression, .text = "smile", .seconds = 0.4});
    const Result<Performance> performance = perform(identity, script);
    ASSERT_TRUE(performance) << performance.error().message;
    const SessionConditions conditions = identity.conditions(1);
    const Take take = takeOf(*performance, conditions, 1);
    EXPECT_EQ(take.split, Split::HeldOut);
    EXPECT_DOUBLE_EQ(take.duration, performance->duration);

    vkface::testing::TempDir dir("synth_take");
    DatasetOptions options;
    options.eye = false;
    ASSERT_TRUE(testing::writeTestDataset(device(), dir / "set", {take}, options));
    const Result<Dataset> d = Dataset::open(dir / "set");
    ASSERT_TRUE(d) << d.error().message;
    ASSERT_EQ(d->frames(Camera::Mouth), framesOver(Camera::Mouth, performance->duration));
    EXPECT_EQ(d->splitOf(Camera::Mouth, 0), Split::HeldOut);
    const std::size_t smile = *rig::indexOf("mouthSmileLeft");
    float most = 0;
    for (std::uint64_t i = 0; i < d->frames(Camera::Mouth); ++i) {
        const double t = static_cast<double>(i) / kMouthFps;
        EXPECT_NEAR(d->labels(Camera::Mouth).weight(i, smile), performance->weightsAt(t)[smile], 1e-6);
        EXPECT_NEAR(d->labels(Camera::Mouth).neutral[i], performance->neutralAt(t), 1e-6);
        most = std::max(most, d->labels(Camera::Mouth).weight(i, smile));
    }
    EXPECT_GT(most, 0.5f) << "the smile is held";
    const nlohmann::json& about = d->sequences()[0].about;
    EXPECT_EQ(about.at("identity").at("seed").get<std::uint32_t>(), identity.seed);
    EXPECT_FLOAT_EQ(about.at("conditions").at("room").get<float>(), conditions.lighting.room);
    EXPECT_EQ(about.at("segments").size(), performance->segments.size());

    // Each frame knows the segment it lies in (what Table 1's training on a part of the script selects by).
    std::map<std::string, int> kinds;
    for (std::uint64_t i = 0; i < d->frames(Camera::Mouth); ++i) {
        const double t = static_cast<double>(i) / kMouthFps;
        std::string expected;
        for (const Segment& s : performance->segments) {
            if (t >= s.start && t < s.end) {
                expected = segmentKindName(s.kind);
                break;
            }
        }
        EXPECT_EQ(d->segmentOf(Camera::Mouth, i), expected) << "frame " << i;
        ++kinds[d->segmentOf(Camera::Mouth, i)];
    }
    EXPECT_GT(kinds["expression"], 0);
    EXPECT_GT(kinds["neutral"], 0);
    // A description without segments (a recording's) says nothing rather than guessing.
    ASSERT_TRUE(
        testing::writeTestDataset(device(), dir / "plain", {testing::testTake(5, Split::Training, 0.1)}, options));
    const Result<Dataset> plain = Dataset::open(dir / "plain");
    ASSERT_TRUE(plain) << plain.error().message;
    EXPECT_EQ(plain->segmentOf(Camera::Mouth, 0), "");
}

} // namespace
} // namespace vkface::synth
