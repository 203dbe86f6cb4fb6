// The network outputs through stream/: the raw weights packet reaches a listener with the weights the other
// sinks got, and the remap reaches both the sinks and the network.
#include "live/device_fallback.hpp"
#include "live/pipeline.hpp"
#include "live/stream_sinks.hpp"
#include "stream/raw_udp.hpp"
#include "tests/live/session_fixture.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>

#include <fstream>

namespace vkface::live {
namespace {

class LiveStreamTest : public testing::DeviceTest {};

TEST_F(LiveStreamTest, RawUdpCarriesTheRemappedWeights) {
    testing::TempDir dir;
    testing::recordLiveSession(dir / "session");
    auto sources = openReplaySources(dir / "session", /*fast=*/true);
    ASSERT_TRUE(sources) << sources.error().message;
    auto listener = stream::RawUdpListener::create({.bind = {"127.0.0.1", 0}});
    ASSERT_TRUE(listener) << listener.error().message;

    std::vector<std::unique_ptr<WeightSink>> sinks;
    StreamOutputs outputs;
    outputs.udp = "127.0.0.1:" + std::to_string(listener->port());
    ASSERT_TRUE(addStreamSinks(outputs, sinks));
    ASSERT_EQ(sinks.size(), 1u);
    EXPECT_TRUE(sinks[0]->sends());
    auto csv = csvSink(dir / "w.csv");
    ASSERT_TRUE(csv);
    sinks.push_back(std::move(*csv));

    // jawOpen remapped from [0, 0] .. a range no random output stays inside: every value becomes 0 or 1.
    {
        std::ofstream remap(dir / "remap.json");
        remap << R"({"jawOpen": [0.0, 0.000001]})";
    }
    PipelineOptions o = testing::livePipelineOptions();
    auto filter = outputFilter({.remapFile = (dir / "remap.json").string(), .minCutoff = 1.0, .beta = 0.5});
    ASSERT_TRUE(filter) << filter.error().message;
    o.filter = std::move(*filter);
    Controls controls;
    std::atomic<bool> stop{false};
    auto summary = runPipeline(*sources, std::move(sinks), o, controls, stop);
    ASSERT_TRUE(summary) << summary.error().message;
    EXPECT_TRUE(summary->endToEndSent);
    EXPECT_EQ(summary->endToEnd.count, summary->mouth.processed);
    EXPECT_EQ(summary->eyeEndToEnd.count, summary->eye.processed);

    auto rows = testing::readWeightRows((dir / "w.csv"));
    ASSERT_TRUE(rows);
    ASSERT_EQ(rows->size(), summary->eye.processed); // a row per instant: every eye frame's time
    // A packet per frame run of either camera; the listener keeps the newest: the last frame's weights, as the
    // CSV has them.
    std::optional<stream::RawFrame> last = listener->wait(std::chrono::milliseconds(2000));
    ASSERT_TRUE(last);
    EXPECT_EQ(listener->stats().accepted, summary->mouth.processed + summary->eye.processed);
    const std::size_t jaw = *rig::indexOf("jawOpen");
    for (std::size_t k = 0; k < rig::kShapeCount; ++k) {
        EXPECT_NEAR(last->weights[k], std::clamp(rows->back().weights[k], 0.0f, 1.0f), 1e-4) << k;
    }
    for (const testing::WeightRow& f : *rows) {
        EXPECT_TRUE(f.weights[jaw] == 0.0f || f.weights[jaw] == 1.0f) << f.weights[jaw];
    }
}

TEST_F(LiveStreamTest, BadEndpointsAreClearErrors) {
    std::vector<std::unique_ptr<WeightSink>> sinks;
    StreamOutputs outputs;
    outputs.babble = "not a port";
    Result<void> r = addStreamSinks(outputs, sinks);
    ASSERT_FALSE(r);
    EXPECT_TRUE(sinks.empty());
    auto missing = outputFilter({.remapFile = "/no/such/remap.json", .minCutoff = 1.0, .beta = 0.5});
    ASSERT_FALSE(missing);
    EXPECT_NE(missing.error().message.find("/no/such/remap.json"), std::string::npos) << missing.error().message;
}

} // namespace
} // namespace vkface::live
