// The state of one `vkface run` (pipeline.hpp): its threads, the device stage they share, the counters and
// latencies. Internal to live/: pipeline.cpp starts and ends the threads, pipeline_steps.cpp runs each
// frame's stages, pipeline_report.cpp makes the status line and the summary.
#pragma once

#include "live/camera_history.hpp"
#include "live/camera_threads.hpp"
#include "live/device_stage.hpp"
#include "live/head_tracker.hpp"
#include "live/inference_first.hpp"
#include "live/latest_frame.hpp"
#include "live/newest.hpp"
#include "live/pipeline.hpp"
#include "live/sink_queue.hpp"
#include "live/stage_guard.hpp"
#include "live/video_output.hpp"
#include "live/weight_output.hpp"

#include <atomic>
#include <memory>
#include <mutex>
#include <optional>

namespace vkface::live {

// What the render thread draws for one mouth frame.
struct RenderJob {
    std::uint64_t frame = 0;
    glm::quat head{1, 0, 0, 0};
    std::optional<RigWeights> hostWeights; // set when smoothing or a remap changed the model's weights
    std::optional<capture::Frame> camera;  // the mouth camera's image, for the video beside the avatar
};

class PipelineRun {
public:
    PipelineRun(LiveSources& sources, const PipelineOptions& options, Controls& controls,
                const std::atomic<bool>& stop);
    Result<RunSummary> run(std::vector<std::unique_ptr<WeightSink>> sinks);

private:
    // pipeline.cpp
    void say(const std::string& text) const;
    Result<void> start(std::vector<std::unique_ptr<WeightSink>> sinks);
    // Makes the model for the first frames, records its steps and runs each once, unsent and uncounted:
    // making the pipelines and recording the command buffers takes seconds on lavapipe, which must not count
    // as the first frame's latency nor hold the cameras' clocks back.
    Result<void> warmUp(const capture::Frame& mouth, const capture::Frame& eye);
    Result<void> runPaced();
    Result<void> runUnpaced();
    void mouthLoop();
    void eyeLoop();
    void renderLoop();
    // The first error ends the run.
    void fail(Error error);
    bool stopping() const { return stop_.load() || ending_.load(); }

    // pipeline_steps.cpp
    // One mouth frame through the mouth step to the sinks, and its render job (drawn now when `renderNow`,
    // else handed to the render thread); false when the run should stop (enough source time).
    Result<bool> mouthFrame(const ArrivedFrame& mouth, bool renderNow);
    Result<void> eyeFrame(const ArrivedFrame& eye);
    Result<void> render(RenderJob& job);
    // Runs `work` on the device stage; false when the device was lost in it (and is replaced: the frame is
    // not run).
    Result<bool> onDevice(PipelineStage stage, std::uint64_t frame, const std::function<Result<void>()>& work);
    Result<void> replaceDevice(const Error& lost);

    // pipeline_report.cpp
    void maybeStatus(bool force = false);
    RunSummary summarize();

    LiveSources& sources_;
    const PipelineOptions& options_;
    Controls& controls_;
    const std::atomic<bool>& stop_;
    const Clock& clock_;
    std::atomic<bool> sourcesStop_{false};
    std::atomic<bool> ending_{false}; // an error, the window closed, enough source time
    std::atomic<bool> mouthDone_{false};
    std::mutex errorMutex_;
    std::optional<Error> error_;

    std::optional<renderer::Avatar> avatar_;
    DeviceOptions deviceOptions_;
    std::unique_ptr<LiveWindow> window_; // before the stage: the stage's swapchain goes first
    std::unique_ptr<DeviceStage> stage_;
    StageGuard guard_;
    std::vector<std::string> notes_; // written before the threads start and under the guard
    std::uint64_t deviceLosses_ = 0;
    std::atomic<bool> ranOnDevice_{false}; // a stage ran on the device since it was made
    std::atomic<bool> eyeApart_{false};    // the stage's eye step has a submission path of its own
    bool renders_ = false;                 // a video
    bool shows_ = false;                   // a window

    LatestFrame mouthSlot_, eyeSlot_;
    CameraThread mouthThread_, eyeThread_;
    std::optional<Error> imuError_;
    HeadTracker head_;
    capture::Frame blankEye_;
    CameraHistory mouthHistory_, eyeHistory_; // configured with the model (they need its k)
    Newest<RenderJob> renderJobs_;
    InferenceFirst turns_;             // the render's turns on the device come after inference's
    std::uint64_t renderReplaced_ = 0; // jobs replaced by a newer one while the render waited its turn

    struct Sink {
        std::unique_ptr<WeightSink> sink;
        std::unique_ptr<SinkQueue<WeightRecord>> queue;
    };
    std::vector<Sink> sinks_;
    std::unique_ptr<WeightOutput> output_; // the records of both cameras' steps, to sinks_
    std::unique_ptr<VideoOutput> video_;
    std::unique_ptr<SinkQueue<VideoFrame>> videoQueue_;
    bool anySends_ = false;

    LatencySamples wait_, inference_, eyeStep_, readback_, render_, toSinks_, endToEnd_, eyeEndToEnd_;
    mutable std::mutex truthMutex_; // the mouth thread adds, the status line reads
    ErrorAccumulator truthError_;
    bool haveTruth_ = false;
    std::atomic<std::uint64_t> processed_{0}, eyeProcessed_{0}, rendered_{0};
    std::uint64_t mismatched_ = 0, eyeMismatched_ = 0;
    std::uint64_t mouthArrivedUnpaced_ = 0, eyeArrivedUnpaced_ = 0;
    std::optional<std::int64_t> firstTimeNs_;
    std::int64_t lastTimeNs_ = 0;
    std::int64_t startWallNs_ = 0;
    double startCpu_ = 0;
    std::int64_t runWallNs_ = 0; // the end of the warm-up
    double runCpu_ = 0;
    void markRunning();
    std::int64_t nextStatusNs_ = 0;
    std::uint64_t statusProcessed_ = 0, statusEye_ = 0;
    std::int64_t statusWallNs_ = 0;
};

} // namespace vkface::live
