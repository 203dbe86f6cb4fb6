// The pipeline on cameras: scripted V4L2 devices through the real camera code, on their own threads. A mouth
// camera unplugged mid-run shows as lost and resumes when it returns.
#include "capture/camera_payloads.hpp"
#include "capture/scripted_v4l2.hpp"
#include "live/device_fallback.hpp"
#include "live/pipeline.hpp"
#include "tests/support/device_fixture.hpp"

#include <gtest/gtest.h>

#include <linux/videodev2.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

namespace vkface::live {
namespace {

using namespace std::chrono_literals;

class LiveCameraTest : public testing::DeviceTest {};

// Counts the weights it receives, for the test's operator thread.
struct Counted {
    std::mutex mutex;
    std::condition_variable cv;
    std::uint64_t records = 0;
};

class CountingSink final : public WeightSink {
public:
    explicit CountingSink(std::shared_ptr<Counted> counted)
        : counted_(std::move(counted)) {}
    std::string name() const override { return "counting"; }
    Result<void> write(const WeightRecord&) override {
        std::lock_guard lock(counted_->mutex);
        ++counted_->records;
        counted_->cv.notify_all();
        return {};
    }

private:
    std::shared_ptr<Counted> counted_;
};

TEST_F(LiveCameraTest, UnpluggedMouthCameraResumes) {
    capture::ScriptedV4l2 api;
    capture::ScriptedCamera cam;
    cam.path = "/dev/video0";
    cam.card = "Test mouth camera";
    cam.formats = {{V4L2_PIX_FMT_YUYV, "YUYV 4:2:2", false, {{80, 60, {30.0}}}}};
    cam.payload = capture::testPatternPayload();
    cam.paced = true;
    cam.faults[5] = capture::ScriptedFault::Unplug;
    api.add(cam);
    auto sources = openCameraSources({.mouth = "/dev/video0", .eye = {}, .imu = {}}, api, capture::systemHid());
    ASSERT_TRUE(sources) << sources.error().message;

    std::mutex mutex;
    std::condition_variable cv;
    std::vector<std::string> said;
    PipelineOptions o;
    o.device = testing::testDeviceOptions();
    o.device.deviceSelector = kLavapipeSelector;
    o.precision = Precision::Fp32;
    o.networks = [] { return face::buildFaceNetworks(face::smallConfig(), 3); };
    o.say = [&](const std::string& text) {
        std::lock_guard lock(mutex);
        said.push_back(text);
        cv.notify_all();
    };
    std::atomic<bool> stop{false};
    auto counted = std::make_shared<Counted>();
    std::uint64_t countedAtReturn = 0;
    // Replugs the camera once it is reported lost, and stops the run once frames from after its return ran.
    std::thread operatorThread([&] {
        std::unique_lock lock(mutex);
        auto saw = [&](const char* what) {
            return std::any_of(said.begin(), said.end(),
                               [what](const std::string& s) { return s.find(what) != std::string::npos; });
        };
        cv.wait_for(lock, 60s, [&] { return saw("was lost"); });
        api.replug("/dev/video0");
        cv.wait_for(lock, 60s, [&] { return saw("is back"); });
        lock.unlock();
        std::unique_lock countLock(counted->mutex);
        countedAtReturn = counted->records;
        counted->cv.wait_for(countLock, 60s, [&] { return counted->records >= countedAtReturn + 3; });
        stop = true;
    });
    std::vector<std::unique_ptr<WeightSink>> sinks;
    sinks.push_back(std::make_unique<CountingSink>(counted));
    Controls controls;
    auto summary = runPipeline(*sources, std::move(sinks), o, controls, stop);
    operatorThread.join();
    ASSERT_TRUE(summary) << summary.error().message;
    ASSERT_GE(said.size(), 2u);
    EXPECT_NE(said[0].find("the mouth camera was lost"), std::string::npos) << said[0];
    EXPECT_NE(said[1].find("the mouth camera is back"), std::string::npos) << said[1];
    EXPECT_EQ(summary->mouth.source.gaps, 1u);
    EXPECT_EQ(summary->mouth.source.reconnects, 1u);
    EXPECT_GE(summary->mouth.processed, countedAtReturn + 3); // frames ran after the camera came back
    // Every frame that arrived ran or was dropped and counted, but for one the run may have stopped before.
    const std::uint64_t accounted =
        summary->mouth.processed + summary->mouth.superseded + summary->mouth.late + summary->mouth.mismatched;
    EXPECT_GE(summary->mouth.arrived, accounted);
    EXPECT_LE(summary->mouth.arrived, accounted + 1);
}

} // namespace
} // namespace vkface::live
