// The network outputs through stream/: the raw weights packet reaches a listener with the weights the other
// sinks got, the remap reaches both the sinks and the network, and liblo's oscdump receives the OSC stream
// with the eye's weights at the eye camera's rate.
#include "live/device_fallback.hpp"
#include "live/pipeline.hpp"
#include "live/stream_sinks.hpp"
#include "stream/raw_udp.hpp"
#include "tests/live/session_fixture.hpp"
#include "tests/stream/osc_dump.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <mutex>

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

// Keeps every record, in order, for the test to compare with what oscdump printed.
class RecordingSink final : public WeightSink {
public:
    explicit RecordingSink(std::shared_ptr<std::vector<WeightRecord>> records)
        : records_(std::move(records)) {}
    std::string name() const override { return "recording"; }
    Result<void> write(const WeightRecord& r) override {
        records_->push_back(r);
        return {};
    }

private:
    std::shared_ptr<std::vector<WeightRecord>> records_;
};

// The Babble form through the pipeline to oscdump: a message per record for each address, so the eye's lids
// arrive once per eye frame run (twice per mouth frame) with the eye step's values, and the jaw with each
// record too, changing only at mouth frames. All other shapes are switched off by the mapping file, so that the
// burst of a fast replay stays far below what a loopback socket buffers.
TEST_F(LiveStreamTest, OscdumpReceivesTheEyeAtItsOwnRate) {
    testing::TempDir dir;
    testing::recordLiveSession(dir / "session");
    auto sources = openReplaySources(dir / "session", /*fast=*/true);
    ASSERT_TRUE(sources) << sources.error().message;
    {
        std::ofstream mapping(dir / "mapping.json");
        mapping << R"({"shapes": {)";
        bool first = true;
        for (const rig::Blendshape& shape : rig::shapes()) {
            if (shape.name != "jawOpen" && shape.name != "eyeBlinkLeft") {
                mapping << (first ? "" : ", ") << '"' << shape.name << "\": null";
                first = false;
            }
        }
        mapping << "}}";
    }
    testing::OscDump dump(dir / "oscdump.txt");
    ASSERT_TRUE(dump.running()) << dump.text();
    std::vector<std::unique_ptr<WeightSink>> sinks;
    StreamOutputs outputs;
    outputs.babble = "127.0.0.1:" + std::to_string(dump.port());
    outputs.oscMapping = (dir / "mapping.json").string();
    ASSERT_TRUE(addStreamSinks(outputs, sinks));
    auto records = std::make_shared<std::vector<WeightRecord>>();
    sinks.push_back(std::make_unique<RecordingSink>(records));
    Controls controls;
    std::atomic<bool> stop{false};
    auto summary = runPipeline(*sources, std::move(sinks), testing::livePipelineOptions(), controls, stop);
    ASSERT_TRUE(summary) << summary.error().message;
    ASSERT_TRUE(dump.sync("/vkface/end"));

    ASSERT_EQ(records->size(), summary->mouth.processed + summary->eye.processed);
    const std::vector<float> lid = dump.series("/LeftEyeLid");
    const std::vector<float> jaw = dump.series("/jawOpen");
    ASSERT_EQ(lid.size(), records->size()) << dump.text();
    ASSERT_EQ(jaw.size(), records->size());
    std::size_t addresses = 0;
    for (const auto& [address, value] : dump.values()) {
        addresses += address.starts_with("/vkface/") ? 0 : 1; // the markers of OscDump's own syncs
    }
    EXPECT_EQ(addresses, 2u) << dump.text();
    const std::size_t blink = *rig::indexOf("eyeBlinkLeft"), jawOpen = *rig::indexOf("jawOpen");
    std::size_t eyeRecords = 0;
    for (std::size_t i = 0; i < records->size(); ++i) {
        const WeightRecord& r = (*records)[i];
        EXPECT_NEAR(lid[i], 1.0f - r.weights[blink], 1e-6) << i; // oscdump prints 6 decimals
        EXPECT_NEAR(jaw[i], r.weights[jawOpen], 1e-6) << i;
        eyeRecords += r.part == WeightPart::Eye;
    }
    EXPECT_EQ(eyeRecords, summary->eye.processed);
    EXPECT_EQ(summary->eye.processed, 2 * summary->mouth.processed - 1);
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
