// The pipeline end to end on lavapipe, with the small network configuration: a short session recorded here
// and replayed as fast as it is read (every frame processed, deterministic), through the model to the sinks
// and the video.
#include "live/device_fallback.hpp"
#include "live/pipeline.hpp"
#include "tests/live/session_fixture.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <condition_variable>
#include <mutex>

namespace vkface::live {
namespace {

using testing::kMouthFrames;

// What a fake sink received, shared with the test: the pipeline owns (and destroys) the sink itself.
struct SinkLog {
    std::mutex mutex;
    std::condition_variable cv;
    bool released = false;
    std::vector<WeightRecord> records;

    void release() {
        std::lock_guard lock(mutex);
        released = true;
        cv.notify_all();
    }
    std::vector<WeightRecord> seen() {
        std::lock_guard lock(mutex);
        return records;
    }
};

// Records what it receives; optionally blocks every write until released (a stalled network).
class FakeSink final : public WeightSink {
public:
    FakeSink(std::shared_ptr<SinkLog> log, bool block, bool sends = false)
        : log_(std::move(log))
        , block_(block)
        , sends_(sends) {}
    std::string name() const override { return "fake"; }
    bool sends() const override { return sends_; }
    Result<void> write(const WeightRecord& r) override {
        std::unique_lock lock(log_->mutex);
        if (block_) {
            log_->cv.wait(lock, [this] { return log_->released; });
        }
        log_->records.push_back(r);
        return {};
    }

private:
    std::shared_ptr<SinkLog> log_;
    bool block_, sends_;
};

class LivePipelineTest : public testing::DeviceTest {
protected:
    void SetUp() override {
        DeviceTest::SetUp();
        testing::recordLiveSession(dir_ / "session");
    }
    PipelineOptions options() { return testing::livePipelineOptions(); }
    Result<LiveSources> replay() { return openReplaySources(dir_ / "session", /*fast=*/true); }

    testing::TempDir dir_;
};

// Frames in, weights out: every recorded mouth frame runs once, every eye frame up to each mouth frame runs
// before it, each frame of either camera makes a record for the sinks (so the eye's weights leave at the eye's
// rate), the CSV has a row per instant (the eye frames' times: every other one a mouth frame's too), the video a
// frame per mouth frame (avatar beside the camera), and the IMU drives the head.
TEST_F(LivePipelineTest, ReplayedSessionToCsvAndVideo) {
    auto sources = replay();
    ASSERT_TRUE(sources) << sources.error().message;
    EXPECT_FALSE(sources->paced);
    std::vector<std::unique_ptr<WeightSink>> sinks;
    auto csv = csvSink(dir_ / "w.csv");
    ASSERT_TRUE(csv) << csv.error().message;
    sinks.push_back(std::move(*csv));
    auto log = std::make_shared<SinkLog>();
    sinks.push_back(std::make_unique<FakeSink>(log, false));
    PipelineOptions o = options();
    o.video.path = dir_ / "v.avi";
    Controls controls;
    std::atomic<bool> stop{false};
    auto summary = runPipeline(*sources, std::move(sinks), o, controls, stop);
    ASSERT_TRUE(summary) << summary.error().message;

    EXPECT_EQ(summary->mouth.arrived, std::uint64_t(kMouthFrames));
    EXPECT_EQ(summary->mouth.processed, std::uint64_t(kMouthFrames));
    EXPECT_EQ(summary->eye.arrived, std::uint64_t(2 * kMouthFrames));
    // Every eye frame up to the last mouth frame ran through the eye step, at the eye's own rate.
    EXPECT_EQ(summary->eye.processed, std::uint64_t(2 * kMouthFrames - 1));
    EXPECT_EQ(summary->eyeStep.count, summary->eye.processed);
    EXPECT_EQ(summary->mouth.restarts + summary->eye.restarts, 0u);
    EXPECT_GE(summary->imuSamples, std::uint64_t(4 * kMouthFrames - 4));

    // The records: eye frame 0, mouth frame 0, then per mouth frame j its two eye frames 2j-1, 2j and itself.
    const std::vector<WeightRecord> records = log->seen();
    ASSERT_EQ(records.size(), summary->mouth.processed + summary->eye.processed);
    EXPECT_EQ(summary->records, records.size());
    std::size_t eyeRecords = 0;
    for (std::size_t i = 0; i < records.size(); ++i) {
        const WeightRecord& r = records[i];
        EXPECT_EQ(r.frame, i);
        const bool mouthRecord = i % 3 == 1;
        EXPECT_EQ(r.part, mouthRecord ? WeightPart::Mouth : WeightPart::Eye) << i;
        eyeRecords += r.part == WeightPart::Eye;
        // The time of the newest frame carried: eye frame n at n/60.
        const std::size_t eyeFrame = (i + 1) / 3 * 2 - (i % 3 == 2 ? 1 : 0);
        EXPECT_NEAR(r.time, double(eyeFrame) / 60, 1e-3) << i;
        for (float w : r.weights) {
            EXPECT_TRUE(std::isfinite(w) && w >= 0.0f && w <= 1.0f);
        }
        if (i == 0) {
            continue;
        }
        const WeightRecord& before = records[i - 1];
        // Each record changes its own part only: the eye's weights come from the eye's steps, between mouth frames.
        const bool eyeSame = std::equal(r.weights.begin() + 50, r.weights.end(), before.weights.begin() + 50);
        const bool mouthSame = std::equal(r.weights.begin(), r.weights.begin() + 50, before.weights.begin());
        EXPECT_EQ(eyeSame, mouthRecord) << i;
        if (i > 1) {
            EXPECT_EQ(mouthSame, !mouthRecord) << i;
        }
    }
    EXPECT_EQ(eyeRecords, summary->eye.processed);

    // The CSV keeps the last record of each instant.
    auto rows = testing::readWeightRows((dir_ / "w.csv"));
    ASSERT_TRUE(rows) << rows.error().message;
    ASSERT_EQ(rows->size(), summary->eye.processed);
    for (std::size_t n = 0; n < rows->size(); ++n) {
        // Row 2j: mouth frame j's record (after eye frame 2j's); row 2j-1: eye frame 2j-1's.
        const WeightRecord& last = records[n % 2 == 0 ? n / 2 * 3 + 1 : (n + 1) / 2 * 3 - 1];
        EXPECT_EQ((*rows)[n].frame, std::int64_t(last.frame)) << n;
        EXPECT_NEAR((*rows)[n].time, double(n) / 60, 1e-3);
        for (std::size_t k = 0; k < rig::kShapeCount; ++k) {
            EXPECT_NEAR((*rows)[n].weights[k], last.weights[k], 1e-4) << "row " << n << " shape " << k;
        }
    }
    // Different frames give different weights: the model really ran on them.
    EXPECT_NE(records.front().weights, records.back().weights);
    ASSERT_EQ(summary->sinks.size(), 3u);
    EXPECT_EQ(summary->sinks[1].written, records.size());
    EXPECT_EQ(summary->sinks[2].written, std::uint64_t(kMouthFrames)); // the video
    EXPECT_TRUE(std::filesystem::file_size(dir_ / "v.avi") > 0);
    EXPECT_EQ(summary->inference.count, std::uint64_t(kMouthFrames));
    EXPECT_FALSE(summary->error); // a recording has no truth
}

// The eye's step on a device of its own (lavapipe has one queue) or, turned off, on the renderer's queue: the
// same records, and the summary says which path it took.
TEST_F(LivePipelineTest, EyeOnItsOwnDeviceSendsTheSameWeights) {
    std::vector<std::vector<WeightRecord>> seen;
    for (const bool apart : {true, false}) {
        auto sources = replay();
        ASSERT_TRUE(sources) << sources.error().message;
        auto log = std::make_shared<SinkLog>();
        std::vector<std::unique_ptr<WeightSink>> sinks;
        sinks.push_back(std::make_unique<FakeSink>(log, false));
        PipelineOptions o = options();
        o.video.path = dir_ / "v.avi";
        o.eyeApart = apart;
        Controls controls;
        std::atomic<bool> stop{false};
        auto summary = runPipeline(*sources, std::move(sinks), o, controls, stop);
        ASSERT_TRUE(summary) << summary.error().message;
        EXPECT_EQ(summary->eyePath.find("second device") != std::string::npos, apart) << summary->eyePath;
        EXPECT_NE(formatSummary(*summary).find("eye step on " + summary->eyePath), std::string::npos);
        EXPECT_EQ(summary->eye.processed, std::uint64_t(2 * kMouthFrames - 1));
        EXPECT_EQ(summary->sinks.back().written, std::uint64_t(kMouthFrames)); // the video
        seen.push_back(log->seen());
    }
    ASSERT_EQ(seen[0].size(), seen[1].size());
    for (std::size_t i = 0; i < seen[0].size(); ++i) {
        EXPECT_EQ(seen[0][i].part, seen[1][i].part) << i;
        for (std::size_t k = 0; k < rig::kShapeCount; ++k) {
            ASSERT_NEAR(seen[0][i].weights[k], seen[1][i].weights[k], 1e-6) << "record " << i << " shape " << k;
        }
    }
}

// A sink that blocks never holds inference up: every frame still runs, and what the full queue could not
// take is dropped and counted.
TEST_F(LivePipelineTest, ABlockedSinkDropsAndInferenceGoesOn) {
    auto sources = replay();
    ASSERT_TRUE(sources);
    std::vector<std::unique_ptr<WeightSink>> sinks;
    auto log = std::make_shared<SinkLog>();
    sinks.push_back(std::make_unique<FakeSink>(log, true, /*sends=*/true));
    PipelineOptions o = options();
    o.sinkQueue = 2;
    // Released only at the pipeline's last status line, after every frame ran: the first line comes as the run
    // starts, the next (with statusSeconds this long) only as it ends.
    o.statusSeconds = 1e9;
    int lines = 0;
    o.status = [log, &lines](const std::string&) {
        if (++lines == 2) {
            log->release();
        }
    };
    Controls controls;
    std::atomic<bool> stop{false};
    auto summary = runPipeline(*sources, std::move(sinks), o, controls, stop);
    ASSERT_TRUE(summary) << summary.error().message;
    EXPECT_EQ(summary->mouth.processed, std::uint64_t(kMouthFrames));
    ASSERT_EQ(summary->sinks.size(), 1u);
    // The first record is in the sink, two wait in the queue, and the rest were dropped.
    EXPECT_EQ(summary->records, summary->mouth.processed + summary->eye.processed);
    EXPECT_EQ(summary->sinks[0].written + summary->sinks[0].dropped, summary->records);
    EXPECT_GE(summary->sinks[0].dropped, summary->records - 3);
    EXPECT_EQ(log->seen().size(), summary->sinks[0].written);
    EXPECT_TRUE(summary->endToEndSent);
}

// The error against a known truth is the mean absolute difference of what the sinks received.
TEST_F(LivePipelineTest, ErrorAgainstKnownTruth) {
    auto sources = replay();
    ASSERT_TRUE(sources);
    RigWeights truth{};
    for (std::size_t i = 0; i < rig::kShapeCount; ++i) {
        truth[i] = float(i % 5) / 4.0f;
    }
    sources->truth = [truth](std::int64_t) { return std::optional<RigWeights>(truth); };
    std::vector<std::unique_ptr<WeightSink>> sinks;
    auto log = std::make_shared<SinkLog>();
    sinks.push_back(std::make_unique<FakeSink>(log, false));
    PipelineOptions o = options();
    o.seconds = 0.19; // 6 frames of the 12
    Controls controls;
    std::atomic<bool> stop{false};
    auto summary = runPipeline(*sources, std::move(sinks), o, controls, stop);
    ASSERT_TRUE(summary) << summary.error().message;
    ASSERT_TRUE(summary->error);
    // Scored at each mouth frame, with the weights its record carried.
    std::vector<WeightRecord> records = log->seen();
    std::erase_if(records, [](const WeightRecord& r) { return r.part != WeightPart::Mouth; });
    ASSERT_EQ(records.size(), 6u);
    EXPECT_EQ(summary->error->frames, records.size());
    double sum = 0;
    for (const WeightRecord& r : records) {
        for (std::size_t i = 0; i < rig::kShapeCount; ++i) {
            sum += std::abs(double(r.weights[i]) - double(truth[i]));
        }
    }
    EXPECT_NEAR(summary->error->overall, sum / double(records.size() * rig::kShapeCount), 1e-6);
    for (std::size_t i = 0; i < rig::kShapeCount; ++i) {
        double shape = 0;
        for (const WeightRecord& r : records) {
            shape += std::abs(double(r.weights[i]) - double(truth[i]));
        }
        EXPECT_NEAR(summary->error->shape[i], shape / double(records.size()), 1e-6) << rig::shapes()[i].name;
    }
}

// The output filter (smoothing, remap) changes what the sinks get, each part on its own camera's frame times;
// the gate controls reach the model.
TEST_F(LivePipelineTest, FilterAndGateControls) {
    auto sources = replay();
    ASSERT_TRUE(sources);
    std::vector<std::unique_ptr<WeightSink>> sinks;
    auto log = std::make_shared<SinkLog>();
    sinks.push_back(std::make_unique<FakeSink>(log, false));
    PipelineOptions o = options();
    o.video.path = dir_ / "v.avi"; // the host-weights render path
    bool sawSmoothing = false;
    std::vector<double> mouthTimes, eyeTimes;
    o.filter = [&](RigWeights& w, double t, bool smoothing, WeightPart part) {
        sawSmoothing = sawSmoothing || smoothing;
        (part == WeightPart::Mouth ? mouthTimes : eyeTimes).push_back(t);
        w[0] = 0.75f;  // the mouth's part: kept from mouth records only
        w[50] = 0.25f; // the eye's
    };
    // beta far below zero: the gate says every mouth is neutral and damps the mouth weights to 0.
    Controls controls({.alpha = 1.0f, .beta = -1e4f}, /*smoothing=*/true);
    std::atomic<bool> stop{false};
    auto summary = runPipeline(*sources, std::move(sinks), o, controls, stop);
    ASSERT_TRUE(summary) << summary.error().message;
    EXPECT_TRUE(sawSmoothing);
    ASSERT_EQ(mouthTimes.size(), summary->mouth.processed);
    ASSERT_EQ(eyeTimes.size(), summary->eye.processed);
    for (std::size_t i = 0; i < mouthTimes.size(); ++i) {
        EXPECT_NEAR(mouthTimes[i], double(i) / 30, 1e-6);
    }
    for (std::size_t i = 0; i < eyeTimes.size(); ++i) {
        EXPECT_NEAR(eyeTimes[i], double(i) / 60, 1e-6);
    }
    const std::vector<WeightRecord> records = log->seen();
    ASSERT_GT(records.size(), 2u);
    // The first record is eye frame 0's, before any mouth frame ran: the mouth's part is the rest face.
    EXPECT_EQ(records[0].part, WeightPart::Eye);
    EXPECT_FLOAT_EQ(records[0].weights[0], 0.0f);
    EXPECT_TRUE(records[0].neutral);
    for (std::size_t n = 1; n < records.size(); ++n) {
        const WeightRecord& r = records[n];
        EXPECT_FLOAT_EQ(r.weights[0], 0.75f);
        EXPECT_FLOAT_EQ(r.weights[50], 0.25f);
        EXPECT_TRUE(r.neutral);
        for (std::size_t i = 1; i < rig::kLowerFaceCount; ++i) {
            EXPECT_NEAR(r.weights[i], 0.0f, 1e-6f) << i;
        }
    }
}

// A device that does not exist: lavapipe takes over, and the message names the device asked for.
TEST_F(LivePipelineTest, FallbackWhenTheNamedDeviceDoesNotExist) {
    DeviceOptions asked = testing::testDeviceOptions();
    asked.deviceSelector = "no-such-gpu-xyz";
    auto opened = openDeviceWithFallback(asked);
    ASSERT_TRUE(opened) << opened.error().message;
    ASSERT_TRUE(opened->fallback);
    EXPECT_NE(opened->fallback->find("no-such-gpu-xyz"), std::string::npos) << *opened->fallback;
    EXPECT_NE(opened->fallback->find("lavapipe"), std::string::npos) << *opened->fallback;
    EXPECT_TRUE(isLavapipe(*opened->device));

    asked.deviceSelector = kLavapipeSelector;
    auto direct = openDeviceWithFallback(asked);
    ASSERT_TRUE(direct) << direct.error().message;
    EXPECT_FALSE(direct->fallback);
}

} // namespace
} // namespace vkface::live
