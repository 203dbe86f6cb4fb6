// The embedded default's source: the held-out synthetic user through the pipeline, as fast as it is read,
// scored against its own truth.
#include "live/pipeline.hpp"
#include "live/synthetic_source.hpp"
#include "synth/performance.hpp"
#include "tests/live/session_fixture.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace vkface::live {
namespace {

class LiveSyntheticTest : public testing::DeviceTest {};

TEST_F(LiveSyntheticTest, SyntheticUserToCsvWithErrorAgainstTruth) {
    SyntheticOptions s;
    s.seconds = 0.3;
    s.paced = false;
    s.device = testing::testDeviceOptions();
    s.mouthWidth = 160;
    s.mouthHeight = 120;
    s.eyeWidth = 80;
    s.eyeHeight = 60;
    auto sources = openSyntheticSources(s);
    ASSERT_TRUE(sources) << sources.error().message;
    ASSERT_TRUE(sources->truth);
    testing::TempDir dir;
    std::vector<std::unique_ptr<WeightSink>> sinks;
    auto csv = csvSink(dir / "w.csv");
    ASSERT_TRUE(csv);
    sinks.push_back(std::move(*csv));
    PipelineOptions o = testing::livePipelineOptions();
    o.video.path = dir / "v.avi";
    Controls controls;
    std::atomic<bool> stop{false};
    auto summary = runPipeline(*sources, std::move(sinks), o, controls, stop);
    ASSERT_TRUE(summary) << summary.error().message;

    // 0.3 s: mouth frames at 0, 1/30, ..., 9/30; eye frames at 0, 1/60, ..., 18/60.
    EXPECT_EQ(summary->mouth.processed, 10u);
    EXPECT_EQ(summary->eye.arrived, 19u);
    auto rows = testing::readWeightRows((dir / "w.csv"));
    ASSERT_TRUE(rows) << rows.error().message;
    ASSERT_EQ(rows->size(), summary->eye.processed); // a row per instant: every eye frame's time
    ASSERT_TRUE(summary->error);
    EXPECT_EQ(summary->error->frames, summary->mouth.processed);
    // The error is the mean absolute difference between the CSV and the truth at each mouth frame's time (every
    // other row's), where the row holds the weights after that mouth frame.
    double sum = 0;
    std::size_t scored = 0;
    for (const testing::WeightRow& f : *rows) {
        if (std::llround(f.time * 60) % 2 != 0) {
            continue;
        }
        ++scored;
        const auto truth = sources->truth(std::int64_t(std::llround(f.time * 1e9)));
        ASSERT_TRUE(truth);
        for (std::size_t k = 0; k < rig::kShapeCount; ++k) {
            sum += std::abs(double(f.weights[k]) - double((*truth)[k]));
        }
    }
    EXPECT_EQ(scored, summary->mouth.processed);
    EXPECT_NEAR(summary->error->overall, sum / double(scored * rig::kShapeCount), 1e-3);
    ASSERT_EQ(summary->sinks.size(), 2u);
    EXPECT_EQ(summary->sinks[1].written, summary->mouth.processed); // video frames
}

} // namespace
} // namespace vkface::live
