// Faults through the pipeline: a device lost mid-run (VK_ERROR_DEVICE_LOST injected at a stage: the mouth
// step, the eye step, the render), on which the run goes on on a fresh lavapipe device and says so; and
// camera gaps, after which the rings of past frames start afresh.
#include "capture/camera_payloads.hpp"
#include "capture/scripted_v4l2.hpp"
#include "live/device_fallback.hpp"
#include "live/pipeline.hpp"
#include "tests/live/session_fixture.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>

#include <linux/videodev2.h>

#include <cmath>
#include <map>
#include <mutex>

namespace vkface::live {
namespace {

using testing::kMouthFrames;

// Loses the device once at each stage's given frame.
struct LossPlan {
    std::mutex mutex;
    std::map<PipelineStage, std::uint64_t> at;

    std::function<Result<void>(PipelineStage, std::uint64_t)> injector() {
        return [this](PipelineStage stage, std::uint64_t frame) -> Result<void> {
            std::lock_guard lock(mutex);
            auto it = at.find(stage);
            if (it == at.end() || it->second != frame) {
                return {};
            }
            at.erase(it);
            return makeError("injected: the device was lost", VK_ERROR_DEVICE_LOST);
        };
    }
};

struct Said {
    std::mutex mutex;
    std::vector<std::string> lines;
    std::size_t count(const std::string& what) {
        std::lock_guard lock(mutex);
        return std::size_t(std::count_if(lines.begin(), lines.end(),
                                         [&](const std::string& l) { return l.find(what) != std::string::npos; }));
    }
};

class LivePipelineFaults : public testing::DeviceTest {
protected:
    PipelineOptions options(Said& said) {
        PipelineOptions o = testing::livePipelineOptions();
        o.say = [&said](const std::string& text) {
            std::lock_guard lock(said.mutex);
            said.lines.push_back(text);
        };
        return o;
    }
    testing::TempDir dir_;
};

// Lost in the mouth step and then in the render of a replayed session (the eye step: on cameras, below): each
// time the run says so and goes on on a fresh lavapipe device; the frame lost with the device does not run,
// the others reach the CSV and the video.
TEST_F(LivePipelineFaults, DeviceLostInMouthStepAndRenderGoesOnOnFreshLavapipe) {
    testing::recordLiveSession(dir_ / "session");
    auto sources = openReplaySources(dir_ / "session", /*fast=*/true);
    ASSERT_TRUE(sources) << sources.error().message;
    Said said;
    PipelineOptions o = options(said);
    o.video.path = dir_ / "v.avi";
    LossPlan plan;
    plan.at = {{PipelineStage::Mouth, 3}, {PipelineStage::Render, 6}};
    o.injectFault = plan.injector();
    std::vector<std::unique_ptr<WeightSink>> sinks;
    auto csv = csvSink(dir_ / "w.csv");
    ASSERT_TRUE(csv) << csv.error().message;
    sinks.push_back(std::move(*csv));
    Controls controls;
    std::atomic<bool> stop{false};
    auto summary = runPipeline(*sources, std::move(sinks), o, controls, stop);
    ASSERT_TRUE(summary) << summary.error().message;

    EXPECT_TRUE(plan.at.empty());
    EXPECT_EQ(summary->deviceLosses, 2u);
    EXPECT_EQ(said.count("was lost (injected: the device was lost); going on with a fresh lavapipe device"), 2u);
    ASSERT_EQ(summary->notes.size(), 2u);
    EXPECT_NE(summary->device.find("llvmpipe"), std::string::npos) << summary->device;
    EXPECT_EQ(summary->mouth.processed, std::uint64_t(kMouthFrames - 1));
    EXPECT_EQ(summary->eye.processed, std::uint64_t(2 * kMouthFrames - 1)); // all up to the last mouth frame
    auto rows = testing::readWeightRows(dir_ / "w.csv");
    ASSERT_TRUE(rows) << rows.error().message;
    ASSERT_EQ(rows->size(), summary->eye.processed); // a row per instant: every eye frame's time
    for (const testing::WeightRow& row : *rows) {
        for (float w : row.weights) {
            EXPECT_TRUE(std::isfinite(w));
        }
    }
    ASSERT_EQ(summary->sinks.size(), 2u);
    EXPECT_EQ(summary->sinks[1].written, summary->mouth.processed - 1); // one render lost with its device
}

// A fresh device lost again before it ran anything ends the run with an error that says so, rather than
// looping.
TEST_F(LivePipelineFaults, ALossBeforeAnythingRanEndsTheRun) {
    testing::recordLiveSession(dir_ / "session");
    auto sources = openReplaySources(dir_ / "session", /*fast=*/true);
    ASSERT_TRUE(sources) << sources.error().message;
    Said said;
    PipelineOptions o = options(said);
    o.injectFault = [](PipelineStage, std::uint64_t) -> Result<void> {
        return makeError("injected: the device was lost", VK_ERROR_DEVICE_LOST);
    };
    Controls controls;
    std::atomic<bool> stop{false};
    auto summary = runPipeline(*sources, {}, o, controls, stop);
    ASSERT_FALSE(summary);
    EXPECT_NE(summary.error().message.find("lost 2 times in this run, the last time before it ran anything"),
              std::string::npos)
        << summary.error().message;
    EXPECT_EQ(said.count("going on with a fresh lavapipe device"), 1u);
}

// On cameras, each with its own inference thread and the render on the calling thread: the device lost in
// the eye step is replaced while the mouth's and the render's threads wait, and all three go on.
TEST_F(LivePipelineFaults, DeviceLostOnCamerasGoesOn) {
    capture::ScriptedV4l2 api;
    auto camera = [](const char* path, std::uint32_t fourcc, std::uint32_t w, std::uint32_t h, double fps) {
        capture::ScriptedCamera c;
        c.path = path;
        c.card = std::string("Test camera ") + path;
        c.formats = {{fourcc, fourcc == V4L2_PIX_FMT_GREY ? "Greyscale" : "YUYV 4:2:2", false, {{w, h, {fps}}}}};
        c.payload = capture::testPatternPayload();
        c.paced = true;
        return c;
    };
    api.add(camera("/dev/video0", V4L2_PIX_FMT_YUYV, 80, 60, 30));
    api.add(camera("/dev/video1", V4L2_PIX_FMT_GREY, 40, 30, 60));
    auto sources =
        openCameraSources({.mouth = "/dev/video0", .eye = "/dev/video1", .imu = {}}, api, capture::systemHid());
    ASSERT_TRUE(sources) << sources.error().message;
    Said said;
    PipelineOptions o = options(said);
    o.video.path = dir_ / "v.avi";
    // The run ends once the eye has run 10 frames past its loss, not after a fixed time: replacing the device
    // takes seconds on a loaded machine. The time limit only bounds a run that never recovers.
    o.seconds = 30;
    LossPlan plan;
    plan.at = {{PipelineStage::Eye, 10}};
    std::atomic<bool> stop{false};
    o.injectFault = [&stop, inject = plan.injector()](PipelineStage stage, std::uint64_t frame) -> Result<void> {
        if (stage == PipelineStage::Eye && frame >= 20) {
            stop = true;
        }
        return inject(stage, frame);
    };
    Controls controls;
    auto summary = runPipeline(*sources, {}, o, controls, stop);
    ASSERT_TRUE(summary) << summary.error().message;
    EXPECT_EQ(summary->deviceLosses, 1u);
    EXPECT_EQ(said.count("going on with a fresh lavapipe device"), 1u);
    EXPECT_GT(summary->mouth.processed, 0u);
    EXPECT_GT(summary->eye.processed, 10u); // the eye went on after its loss
    EXPECT_EQ(summary->eyeStep.count, summary->eye.processed);
    ASSERT_EQ(summary->sinks.size(), 1u);
    EXPECT_GT(summary->sinks[0].written, 0u);
    // Every eye frame that arrived ran, was dropped and counted, or was lost with the device, but for one the
    // run may have stopped before.
    const std::uint64_t accounted = summary->eye.processed + summary->eye.superseded + summary->eye.late + 1;
    EXPECT_GE(summary->eye.arrived, accounted);
    EXPECT_LE(summary->eye.arrived, accounted + 1);
}

// A lost camera (a gap record) and a jump in the clock start the rings afresh: the mouth's twice, the eye's
// once; every frame still runs.
TEST_F(LivePipelineFaults, CameraGapsRestartTheRings) {
    testing::recordLiveSession(dir_ / "session", {.mouthGapBefore = 4, .jumpAt = 8, .jumpNs = 500'000'000});
    auto sources = openReplaySources(dir_ / "session", /*fast=*/true);
    ASSERT_TRUE(sources) << sources.error().message;
    Said said;
    Controls controls;
    std::atomic<bool> stop{false};
    auto summary = runPipeline(*sources, {}, options(said), controls, stop);
    ASSERT_TRUE(summary) << summary.error().message;
    EXPECT_EQ(summary->mouth.processed, std::uint64_t(kMouthFrames));
    EXPECT_EQ(summary->mouth.restarts, 2u);
    EXPECT_EQ(summary->eye.restarts, 1u);
    EXPECT_EQ(summary->eye.processed, std::uint64_t(2 * kMouthFrames - 1));
}

} // namespace
} // namespace vkface::live
