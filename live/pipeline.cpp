#include "live/pipeline.hpp"

#include "live/pipeline_run.hpp"
#include "live/thread_priority.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <thread>

namespace vkface::live {

using capture::SourceEvent;

namespace {

constexpr int kVideoNiceSteps = 5; // CFS: about a third of a normal thread's share when the cores are contended
// The longest the render waits for inference, in mouth frame periods: it still draws when inference alone
// fills the device.
constexpr double kRenderMaxWaitPeriods = 2;

} // namespace

PipelineRun::PipelineRun(LiveSources& sources, const PipelineOptions& options, Controls& controls,
                         const std::atomic<bool>& stop)
    : sources_(sources)
    , options_(options)
    , controls_(controls)
    , stop_(stop)
    , clock_(options.clock ? *options.clock : systemClock())
    , mouthSlot_(clock_, std::int64_t(1e9 / options.mouthFps))
    , eyeSlot_(clock_, std::int64_t(1e9 / options.eyeFps)) {}

void PipelineRun::say(const std::string& text) const {
    if (options_.say) {
        options_.say(text);
    }
}

void PipelineRun::fail(Error error) {
    {
        std::lock_guard lock(errorMutex_);
        if (!error_) {
            error_ = std::move(error);
        }
    }
    ending_ = true;
}

Result<void> PipelineRun::start(std::vector<std::unique_ptr<WeightSink>> sinks) {
    const bool rendering = !options_.video.path.empty();
    deviceOptions_ = options_.device;
    if (options_.window) {
        VKFACE_ASSIGN(window_, LiveWindow::open(options_.windowWidth, options_.windowHeight));
        for (const std::string& e : window_->instanceExtensions()) {
            deviceOptions_.instanceExtensions.push_back(e);
        }
        std::vector<std::string> extensions = {VK_KHR_SWAPCHAIN_EXTENSION_NAME}; // as the window's users do
        extensions.insert(extensions.end(), deviceOptions_.deviceExtensions.begin(),
                          deviceOptions_.deviceExtensions.end());
        deviceOptions_.deviceExtensions = std::move(extensions);
    }
    if (rendering || window_) {
        VKFACE_ASSIGN(
            renderer::Avatar avatar,
            renderer::loadAvatar(options_.render.avatar, {.appearance = {}, .mappingFile = options_.render.mapping}));
        for (const std::string& w : avatar.warnings) {
            say("warning: " + w);
        }
        if (!avatar.rig.report.missingWarning().empty()) {
            say("warning: " + avatar.rig.report.missingWarning());
        }
        avatar_.emplace(std::move(avatar));
    }
    VKFACE_ASSIGN(stage_, DeviceStage::create(deviceOptions_, options_, avatar_ ? &*avatar_ : nullptr, window_.get()));
    renders_ = stage_->rendering();
    shows_ = stage_->showing();
    eyeApart_ = stage_->eyeApart(); // and where it runs is in the summary (RunSummary::eyePath)
    if (stage_->fallback()) {
        notes_.push_back(*stage_->fallback());
        say(*stage_->fallback());
    }
    for (std::unique_ptr<WeightSink>& s : sinks) {
        WeightSink* raw = s.get();
        anySends_ = anySends_ || raw->sends();
        auto queue = std::make_unique<SinkQueue<WeightRecord>>(
            raw->name(), options_.sinkQueue,
            [this, raw](WeightRecord& r) -> Result<void> {
                VKFACE_TRY(raw->write(r));
                if (raw->sends()) {
                    (r.part == WeightPart::Eye ? eyeEndToEnd_ : endToEnd_).add(clock_.nowNs() - r.arrivalNs);
                }
                return {};
            },
            [raw] { return raw->finish(); });
        sinks_.push_back({std::move(s), std::move(queue)});
    }
    output_ = std::make_unique<WeightOutput>(options_.filter, [this](const WeightRecord& r) {
        for (Sink& s : sinks_) {
            s.queue->offer(r);
        }
    });
    if (rendering) {
        video_ = std::make_unique<VideoOutput>(options_.video.path, options_.video.fps);
        VideoOutput* v = video_.get();
        // Composing and encoding the video is the largest CPU work outside the device's: it yields the cores to
        // inference and the device's own threads when they are short (a frame it cannot keep up with is dropped).
        videoQueue_ = std::make_unique<SinkQueue<VideoFrame>>(
            "video " + options_.video.path.string(), options_.sinkQueue,
            [v, lowered = false](VideoFrame& f) mutable {
                if (!lowered) {
                    nameThread("vkface-video");
                    lowerThreadPriority(kVideoNiceSteps);
                    lowered = true;
                }
                return v->write(f);
            },
            [v] { return v->close(); });
    }
    blankEye_.reshape(320, 240, capture::PixelFormat::Gray8);
    std::fill(blankEye_.pixels.begin(), blankEye_.pixels.end(), std::uint8_t(0));
    return {};
}

Result<void> PipelineRun::warmUp(const capture::Frame& mouth, const capture::Frame& eye) {
    VKFACE_TRY(stage_->ensureModel(mouth, eye));
    VKFACE_TRY(applyGate(*stage_, controls_));
    face::FaceModel& model = stage_->model();
    VKFACE_TRY(model.setMouthFrame(mouth.pixels));
    VKFACE_TRY(model.stepMouth());
    VKFACE_TRY(model.setEyeFrame(eye.pixels));
    VKFACE_TRY(model.stepEye());
    // The first frames of the run start the histories: the warm-up's frames are not the run's.
    model.resetHistory(face::FaceModel::Camera::Mouth);
    model.resetHistory(face::FaceModel::Camera::Eye);
    mouthHistory_.configure(model.frameOffset(), options_.mouthFps);
    eyeHistory_.configure(model.frameOffset(), options_.eyeFps);
    if (renders_) {
        VKFACE_TRY(stage_->render(glm::quat(1, 0, 0, 0), nullptr));
    }
    return {};
}

void PipelineRun::mouthLoop() {
    nameThread("vkface-mouth");
    ArrivedFrame mouth;
    while (!stopping()) {
        const TakeResult taken = mouthSlot_.take(mouth, std::chrono::milliseconds(100));
        if (taken == TakeResult::Closed) {
            break;
        }
        if (taken == TakeResult::Timeout) {
            continue;
        }
        Result<bool> more = mouthFrame(mouth, /*renderNow=*/false);
        if (!more) {
            fail(std::move(more).error());
            break;
        }
        if (!*more) {
            break;
        }
    }
    mouthDone_ = true;
    renderJobs_.close();
}

void PipelineRun::eyeLoop() {
    nameThread("vkface-eye");
    ArrivedFrame eye;
    while (!stopping() && !mouthDone_.load()) {
        const TakeResult taken = eyeSlot_.take(eye, std::chrono::milliseconds(100));
        if (taken == TakeResult::Closed) {
            break;
        }
        if (taken == TakeResult::Timeout) {
            continue;
        }
        if (Result<void> ran = eyeFrame(eye); !ran) {
            fail(std::move(ran).error());
            break;
        }
    }
}

// On the calling thread: GLFW wants the window's events handled on the thread that made it.
void PipelineRun::renderLoop() {
    for (;;) {
        std::optional<RenderJob> job = renderJobs_.take(std::chrono::milliseconds(100));
        if (job) {
            // Inference first (inference_first.hpp); a newer job that came meanwhile replaces this one.
            const auto maxWait =
                std::chrono::nanoseconds(std::int64_t(kRenderMaxWaitPeriods * 1e9 / options_.mouthFps));
            // A running step (mouth or eye) holds the render back on either path (pipeline_steps.cpp); a waiting eye
            // frame only where the eye shares the render's queue: on a path of its own it does not wait behind one.
            turns_.awaitTurn(maxWait,
                             [this] { return mouthSlot_.waiting() || (!eyeApart_.load() && eyeSlot_.waiting()); });
            if (std::optional<RenderJob> newer = renderJobs_.take(std::chrono::milliseconds(0))) {
                job = std::move(newer);
                ++renderReplaced_;
            }
            if (Result<void> drawn = render(*job); !drawn) {
                fail(std::move(drawn).error());
            }
        }
        maybeStatus();
        if (window_ && !window_->poll(controls_, [this](const std::string& text) { say(text); })) {
            ending_ = true; // the window was closed
        }
        if (!job && renderJobs_.closed()) {
            break;
        }
    }
}

Result<void> PipelineRun::runPaced() {
    bool warm = false;
    if (sources_.sampleFrames) {
        capture::Frame mouthSample, eyeSample;
        VKFACE_TRY(sources_.sampleFrames(mouthSample, eyeSample));
        VKFACE_TRY(warmUp(mouthSample, sources_.eye ? eyeSample : blankEye_));
        warm = true;
    }
    std::vector<std::thread> sourceThreads;
    auto sayFn = [this](const std::string& text) { say(text); };
    sourceThreads.emplace_back([this, sayFn] {
        nameThread("vkface-mouthcam");
        readCamera(*sources_.mouth, mouthSlot_, mouthThread_, mouthHistory_, "mouth", sourcesStop_, sayFn);
    });
    if (sources_.eye) {
        sourceThreads.emplace_back([this, sayFn] {
            nameThread("vkface-eyecam");
            readCamera(*sources_.eye, eyeSlot_, eyeThread_, eyeHistory_, "eye", sourcesStop_, sayFn);
        });
    }
    if (sources_.imu) {
        sourceThreads.emplace_back([this] {
            nameThread("vkface-imu");
            imuError_ = readImu(*sources_.imu, head_, sourcesStop_);
        });
    }
    Result<void> outcome;
    bool sourcesOver = false;
    while (!warm && !stop_.load()) {
        // Cameras: the model is made for the first frames' layouts (the eye's, if it comes soon).
        ArrivedFrame mouth, eye;
        const TakeResult taken = mouthSlot_.take(mouth, std::chrono::milliseconds(100));
        maybeStatus();
        if (taken == TakeResult::Closed) {
            sourcesOver = true;
            break;
        }
        if (taken == TakeResult::Timeout) {
            continue;
        }
        bool haveEye = false;
        for (int i = 0; sources_.eye && !haveEye && i < 50 && eyeThread_.state != CameraState::Ended; ++i) {
            haveEye = eyeSlot_.take(eye, std::chrono::milliseconds(100)) == TakeResult::Frame;
        }
        outcome = warmUp(mouth.frame, haveEye ? eye.frame : blankEye_);
        if (!outcome) {
            break;
        }
        warm = true;
        mouthSlot_.resetCounts(); // the frames that came during the warm-up are not the pipeline's drops
        eyeSlot_.resetCounts();
    }
    if (warm && !sourcesOver) {
        markRunning();
        std::thread mouthInference([this] { mouthLoop(); });
        std::thread eyeInference;
        if (sources_.eye) {
            eyeInference = std::thread([this] { eyeLoop(); });
        }
        renderLoop();
        mouthInference.join();
        if (eyeInference.joinable()) {
            eyeInference.join();
        }
    }
    sourcesStop_ = true;
    for (std::thread& t : sourceThreads) {
        t.join();
    }
    VKFACE_TRY(outcome);
    if (error_) {
        return *error_;
    }
    for (CameraThread* t : {&mouthThread_, &eyeThread_}) {
        if (t->state == CameraState::Failed && t->error) {
            return *t->error;
        }
    }
    if (imuError_) {
        return *imuError_;
    }
    return {};
}

Result<void> PipelineRun::runUnpaced() {
    ArrivedFrame mouth;
    std::vector<ArrivedFrame> eyes; // those captured up to the mouth frame, in order
    ArrivedFrame eyeNext;
    bool haveEyeNext = false, eyeEnded = !sources_.eye;
    capture::Frame lastEye;
    bool haveEye = false;
    capture::ImuSample imu;
    bool haveImu = false, imuEnded = !sources_.imu, warm = false;
    while (!stop_.load() && !ending_.load()) {
        VKFACE_ASSIGN(SourceEvent event, sources_.mouth->next(mouth.frame));
        maybeStatus();
        if (event == SourceEvent::End) {
            break;
        }
        if (event == SourceEvent::Gap) {
            mouthHistory_.lost();
        }
        if (event != SourceEvent::Frame) {
            continue;
        }
        mouth.arrivalNs = clock_.nowNs();
        mouthHistory_.arrived(mouth.frame.timeNs);
        ++mouthArrivedUnpaced_;
        eyes.clear();
        while (!eyeEnded) {
            if (!haveEyeNext) {
                VKFACE_ASSIGN(SourceEvent e, sources_.eye->next(eyeNext.frame));
                eyeEnded = e == SourceEvent::End;
                haveEyeNext = e == SourceEvent::Frame;
                if (e == SourceEvent::Gap) {
                    eyeHistory_.lost();
                }
                if (haveEyeNext) {
                    ++eyeArrivedUnpaced_;
                    eyeNext.arrivalNs = clock_.nowNs();
                    eyeHistory_.arrived(eyeNext.frame.timeNs);
                }
                continue;
            }
            if (eyeNext.frame.timeNs > mouth.frame.timeNs) {
                break;
            }
            eyes.push_back(eyeNext);
            haveEyeNext = false;
        }
        while (!imuEnded) {
            if (!haveImu) {
                VKFACE_ASSIGN(SourceEvent e, sources_.imu->next(imu));
                imuEnded = e == SourceEvent::End;
                haveImu = e == SourceEvent::Frame;
                continue;
            }
            if (imu.timeNs > mouth.frame.timeNs) {
                break;
            }
            head_.update(imu);
            haveImu = false;
        }
        if (!eyes.empty()) {
            lastEye = eyes.back().frame;
            haveEye = true;
        }
        if (!warm) {
            VKFACE_TRY(warmUp(mouth.frame, haveEye ? lastEye : blankEye_));
            warm = true;
            markRunning();
            mouth.arrivalNs = clock_.nowNs(); // the frame runs again now, as the first one
        }
        for (const ArrivedFrame& eye : eyes) {
            VKFACE_TRY(eyeFrame(eye));
        }
        VKFACE_ASSIGN(bool more, mouthFrame(mouth, /*renderNow=*/true));
        if (window_ && !window_->poll(controls_, [this](const std::string& text) { say(text); })) {
            break; // the window was closed
        }
        if (!more) {
            break;
        }
    }
    if (error_) {
        return *error_;
    }
    return {};
}

void PipelineRun::markRunning() {
    runWallNs_ = capture::monotonicNs();
    runCpu_ = processCpuSeconds();
}

Result<RunSummary> PipelineRun::run(std::vector<std::unique_ptr<WeightSink>> sinks) {
    VKFACE_CHECK(sources_.mouth);
    VKFACE_CHECK(options_.networks);
    startWallNs_ = capture::monotonicNs();
    startCpu_ = processCpuSeconds();
    VKFACE_TRY(start(std::move(sinks)));
    Result<void> ran = sources_.paced ? runPaced() : runUnpaced();
    maybeStatus(true);
    RunSummary summary = summarize();
    VKFACE_TRY(ran);
    return summary;
}

Result<RunSummary> runPipeline(LiveSources& sources, std::vector<std::unique_ptr<WeightSink>> sinks,
                               const PipelineOptions& options, Controls& controls, const std::atomic<bool>& stop) {
    PipelineRun run(sources, options, controls, stop);
    return run.run(std::move(sinks));
}

} // namespace vkface::live
