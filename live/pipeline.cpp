#include "live/pipeline.hpp"

#include "capture/orientation.hpp"
#include "live/device_stage.hpp"
#include "live/head_tracker.hpp"
#include "live/latest_frame.hpp"
#include "live/live_window.hpp"
#include "live/sink_queue.hpp"
#include "live/video_output.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <thread>

namespace vkface::live {

namespace {

using capture::SourceEvent;

// What a camera's thread says about its camera, for the status line and the messages.
enum class CameraState { Starting, Streaming, Lost, Ended, Failed };

struct CameraThread {
    std::atomic<CameraState> state{CameraState::Starting};
    std::atomic<std::uint64_t> gaps{0};
    std::optional<Error> error; // written before state becomes Failed
};

class Run {
public:
    Run(LiveSources& sources, const PipelineOptions& options, Controls& controls, const std::atomic<bool>& stop)
        : sources_(sources)
        , options_(options)
        , controls_(controls)
        , stop_(stop)
        , clock_(options.clock ? *options.clock : systemClock())
        , mouthSlot_(clock_, std::int64_t(1e9 / options.mouthFps))
        , eyeSlot_(clock_, 0) {}

    Result<RunSummary> run(std::vector<std::unique_ptr<WeightSink>> sinks);

private:
    void say(const std::string& text) const {
        if (options_.say) {
            options_.say(text);
        }
    }
    Result<void> start(std::vector<std::unique_ptr<WeightSink>> sinks);
    Result<void> runPaced();
    Result<void> runUnpaced();
    // One mouth frame through the model to the sinks; false when the run should stop (enough source time).
    Result<bool> process(ArrivedFrame& mouth, const capture::Frame& eye);
    Result<bool> processOnce(ArrivedFrame& mouth, const capture::Frame& eye);
    // Makes the model for the first frames and runs it once, unsent and uncounted: making the pipelines and
    // recording the command buffers takes seconds on lavapipe, which must not count as the first frame's
    // latency nor hold the cameras' clocks back.
    Result<void> warmUp(const capture::Frame& mouth, const capture::Frame& eye);
    Result<void> recoverDevice(const Error& lost);
    void cameraLoop(capture::FrameSource& source, LatestFrame& slot, CameraThread& t, const char* name);
    void imuLoop();
    void maybeStatus(bool force = false);
    RunSummary summarize();

    LiveSources& sources_;
    const PipelineOptions& options_;
    Controls& controls_;
    const std::atomic<bool>& stop_;
    const Clock& clock_;
    std::atomic<bool> sourcesStop_{false};

    std::optional<renderer::Avatar> avatar_;
    DeviceOptions deviceOptions_;
    std::unique_ptr<LiveWindow> window_; // before the stage: the stage's swapchain goes first
    std::unique_ptr<DeviceStage> stage_;
    std::vector<std::string> notes_;

    LatestFrame mouthSlot_, eyeSlot_;
    CameraThread mouthThread_, eyeThread_;
    std::optional<Error> imuError_;
    HeadTracker head_;
    capture::Frame blankEye_;

    struct Sink {
        std::unique_ptr<WeightSink> sink;
        std::unique_ptr<SinkQueue<WeightRecord>> queue;
    };
    std::vector<Sink> sinks_;
    std::unique_ptr<VideoOutput> video_;
    std::unique_ptr<SinkQueue<VideoFrame>> videoQueue_;
    bool anySends_ = false;

    LatencySamples wait_, inference_, readback_, render_, toSinks_, endToEnd_;
    ErrorAccumulator error_;
    bool haveTruth_ = false;
    std::uint64_t processed_ = 0, eyeProcessed_ = 0, eyeNotRun_ = 0, mismatched_ = 0, eyeArrivedUnpaced_ = 0;
    std::uint64_t mouthArrivedUnpaced_ = 0;
    std::optional<std::int64_t> firstTimeNs_;
    std::int64_t lastTimeNs_ = 0;
    std::int64_t startWallNs_ = 0;
    double startCpu_ = 0;
    std::int64_t nextStatusNs_ = 0;
    std::uint64_t statusProcessed_ = 0, statusEye_ = 0;
    std::int64_t statusWallNs_ = 0;
};

Result<void> Run::start(std::vector<std::unique_ptr<WeightSink>> sinks) {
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
                    endToEnd_.add(clock_.nowNs() - r.arrivalNs);
                }
                return {};
            },
            [raw] { return raw->finish(); });
        sinks_.push_back({std::move(s), std::move(queue)});
    }
    if (rendering) {
        video_ = std::make_unique<VideoOutput>(options_.video.path, options_.video.fps);
        VideoOutput* v = video_.get();
        videoQueue_ = std::make_unique<SinkQueue<VideoFrame>>(
            "video " + options_.video.path.string(), options_.sinkQueue, [v](VideoFrame& f) { return v->write(f); },
            [v] { return v->close(); });
    }
    blankEye_.reshape(320, 240, capture::PixelFormat::Gray8);
    std::fill(blankEye_.pixels.begin(), blankEye_.pixels.end(), std::uint8_t(0));
    return {};
}

Result<void> Run::recoverDevice(const Error& lost) {
    if (isLavapipe(stage_->device())) {
        return Error(lost).context("the device was lost, and it was lavapipe already");
    }
    const std::string note = fmt::format("the device {} was lost ({}); going on with lavapipe, Mesa's CPU driver",
                                         stage_->device().describe(), lost.message);
    say(note);
    notes_.push_back(note);
    stage_.reset();
    DeviceOptions cpu = deviceOptions_;
    cpu.deviceSelector = kLavapipeSelector;
    VKFACE_ASSIGN(stage_, DeviceStage::create(cpu, options_, avatar_ ? &*avatar_ : nullptr, window_.get()));
    return {};
}

Result<void> Run::warmUp(const capture::Frame& mouth, const capture::Frame& eye) {
    VKFACE_TRY(stage_->ensureModel(mouth, eye));
    VKFACE_TRY(applyGate(*stage_, controls_));
    VKFACE_TRY(stage_->model().setFrames(mouth.pixels, eye.pixels));
    VKFACE_TRY(stage_->model().step());
    if (stage_->rendering()) {
        VKFACE_TRY(stage_->render(glm::quat(1, 0, 0, 0), nullptr));
    }
    return {};
}

Result<bool> Run::process(ArrivedFrame& mouth, const capture::Frame& eye) {
    Result<bool> r = processOnce(mouth, eye);
    if (!r && isDeviceLost(r.error())) {
        VKFACE_TRY(recoverDevice(r.error()));
        return true; // this frame is lost with the device; the next one runs on lavapipe
    }
    return r;
}

Result<bool> Run::processOnce(ArrivedFrame& mouth, const capture::Frame& eye) {
    VKFACE_TRY(stage_->ensureModel(mouth.frame, eye));
    if (!stage_->fits(mouth.frame, eye)) {
        ++mismatched_; // a camera that came back in another mode
        return true;
    }
    if (!firstTimeNs_) {
        firstTimeNs_ = mouth.frame.timeNs;
    }
    const double t = double(mouth.frame.timeNs - *firstTimeNs_) * 1e-9;
    if (options_.seconds > 0 && t >= options_.seconds) {
        return false;
    }
    lastTimeNs_ = mouth.frame.timeNs;
    VKFACE_TRY(applyGate(*stage_, controls_));

    const std::int64_t t0 = clock_.nowNs();
    VKFACE_TRY(stage_->model().setFrames(mouth.frame.pixels, eye.pixels));
    VKFACE_TRY(stage_->model().step());
    const std::int64_t t1 = clock_.nowNs();
    VKFACE_ASSIGN(std::vector<float> weights, stage_->model().readWeights());
    VKFACE_ASSIGN(float logit, stage_->model().readLogit());
    const std::int64_t t2 = clock_.nowNs();

    WeightRecord record;
    record.frame = processed_;
    record.time = t;
    record.arrivalNs = mouth.arrivalNs;
    VKFACE_CHECK(weights.size() == rig::kShapeCount);
    // The rig's weights are in [0, 1] (the labels format, the senders); an untrained network's are not.
    std::transform(weights.begin(), weights.end(), record.weights.begin(),
                   [](float w) { return std::clamp(w, 0.0f, 1.0f); });
    const ops::GateControls gate = controls_.gate();
    record.neutral = gate.alpha * (logit + gate.beta) < 0.0f; // sigmoid(alpha (psi_N + beta)) < 1/2
    bool changed = false;
    if (options_.filter) {
        const RigWeights before = record.weights;
        options_.filter(record.weights, t, controls_.smoothing());
        changed = before != record.weights;
    }
    if (sources_.truth) {
        if (std::optional<RigWeights> truth = sources_.truth(mouth.frame.timeNs)) {
            error_.add(record.weights, *truth);
            haveTruth_ = true;
        }
    }
    const glm::quat head = head_.at(sources_, mouth.frame.timeNs, controls_.takeRecenter());
    std::optional<renderer::Image> image;
    if (stage_->rendering()) {
        VKFACE_ASSIGN(image, stage_->render(head, changed ? &record.weights : nullptr));
    }
    if (stage_->showing()) {
        VKFACE_TRY(stage_->show(head, changed ? &record.weights : nullptr));
    }
    const std::int64_t t3 = clock_.nowNs();
    for (Sink& s : sinks_) {
        s.queue->offer(record);
    }
    if (!anySends_) {
        endToEnd_.add(t3 - mouth.arrivalNs);
    }
    toSinks_.add(t3 - mouth.arrivalNs);
    if (image && videoQueue_) {
        VideoFrame frame{std::move(*image), std::nullopt};
        if (options_.video.besideCamera) {
            frame.camera = mouth.frame; // a copy: the camera's buffer goes back to its thread
        }
        videoQueue_->offer(std::move(frame));
    }
    wait_.add(t0 - mouth.arrivalNs);
    inference_.add(t1 - t0);
    readback_.add(t2 - t1);
    render_.add(t3 - t2);
    ++processed_;
    ++eyeProcessed_;
    if (window_ && !window_->poll(controls_, [this](const std::string& text) { say(text); })) {
        return false; // the window was closed
    }
    return true;
}

void Run::cameraLoop(capture::FrameSource& source, LatestFrame& slot, CameraThread& t, const char* name) {
    capture::Frame frame;
    while (!sourcesStop_.load()) {
        Result<SourceEvent> event = source.next(frame);
        if (!event) {
            t.error = std::move(event).error().context(fmt::format("the {} camera", name));
            t.state = CameraState::Failed;
            break;
        }
        if (*event == SourceEvent::End) {
            t.state = CameraState::Ended;
            break;
        }
        if (*event == SourceEvent::Gap) {
            ++t.gaps;
            if (t.state.exchange(CameraState::Lost) != CameraState::Lost) {
                say(fmt::format("the {} camera was lost; waiting for it to come back ({})", name, source.describe()));
            }
            continue;
        }
        if (*event == SourceEvent::Idle) {
            continue;
        }
        if (t.state.exchange(CameraState::Streaming) == CameraState::Lost) {
            say(fmt::format("the {} camera is back ({})", name, source.describe()));
        }
        slot.put(frame);
    }
    slot.close();
}

void Run::imuLoop() {
    capture::ImuSample sample;
    while (!sourcesStop_.load()) {
        Result<SourceEvent> event = sources_.imu->next(sample);
        if (!event) {
            imuError_ = std::move(event).error().context("the IMU");
            break;
        }
        if (*event == SourceEvent::End) {
            break;
        }
        if (*event == SourceEvent::Frame) {
            head_.update(sample);
        }
    }
}

Result<void> Run::runPaced() {
    bool warm = false;
    if (sources_.sampleFrames) {
        capture::Frame mouthSample, eyeSample;
        VKFACE_TRY(sources_.sampleFrames(mouthSample, eyeSample));
        VKFACE_TRY(warmUp(mouthSample, sources_.eye ? eyeSample : blankEye_));
        warm = true;
    }
    std::vector<std::thread> threads;
    threads.emplace_back([this] { cameraLoop(*sources_.mouth, mouthSlot_, mouthThread_, "mouth"); });
    if (sources_.eye) {
        threads.emplace_back([this] { cameraLoop(*sources_.eye, eyeSlot_, eyeThread_, "eye"); });
    }
    if (sources_.imu) {
        threads.emplace_back([this] { imuLoop(); });
    }
    ArrivedFrame mouth, eye;
    bool haveEye = false;
    Result<void> outcome;
    while (!stop_.load()) {
        const TakeResult taken = mouthSlot_.take(mouth, std::chrono::milliseconds(100));
        maybeStatus();
        if (taken == TakeResult::Closed) {
            break;
        }
        if (taken == TakeResult::Timeout) {
            continue;
        }
        if (sources_.eye && eyeSlot_.takeIfNew(eye)) {
            haveEye = true;
        }
        if (!warm) {
            // The eye camera's first frame, if it comes soon, so that the model is made for its layout.
            for (int i = 0; sources_.eye && !haveEye && i < 50 && eyeThread_.state != CameraState::Ended; ++i) {
                haveEye = eyeSlot_.take(eye, std::chrono::milliseconds(100)) == TakeResult::Frame;
            }
            if (Result<void> w = warmUp(mouth.frame, haveEye ? eye.frame : blankEye_); !w) {
                outcome = std::move(w).error();
                break;
            }
            warm = true;
            mouthSlot_.resetCounts(); // the frames that came during the warm-up are not the pipeline's drops
            eyeSlot_.resetCounts();
            continue;
        }
        Result<bool> more = process(mouth, haveEye ? eye.frame : blankEye_);
        if (!more) {
            outcome = std::move(more).error();
            break;
        }
        if (!*more) {
            break;
        }
    }
    sourcesStop_ = true;
    for (std::thread& t : threads) {
        t.join();
    }
    VKFACE_TRY(outcome);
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

Result<void> Run::runUnpaced() {
    ArrivedFrame mouth;
    capture::Frame eye, eyeNext;
    bool haveEye = false, haveEyeNext = false, eyeEnded = !sources_.eye, eyeUnused = false;
    capture::ImuSample imu;
    bool haveImu = false, imuEnded = !sources_.imu, warm = false;
    while (!stop_.load()) {
        VKFACE_ASSIGN(SourceEvent event, sources_.mouth->next(mouth.frame));
        maybeStatus();
        if (event == SourceEvent::End) {
            break;
        }
        if (event != SourceEvent::Frame) {
            continue;
        }
        mouth.arrivalNs = clock_.nowNs();
        ++mouthArrivedUnpaced_;
        // The eye frames and IMU samples captured up to this mouth frame.
        while (!eyeEnded) {
            if (!haveEyeNext) {
                VKFACE_ASSIGN(SourceEvent e, sources_.eye->next(eyeNext));
                eyeEnded = e == SourceEvent::End;
                haveEyeNext = e == SourceEvent::Frame;
                eyeArrivedUnpaced_ += haveEyeNext ? 1 : 0;
                continue;
            }
            if (eyeNext.timeNs > mouth.frame.timeNs) {
                break;
            }
            eyeNotRun_ += eyeUnused ? 1 : 0;
            std::swap(eye, eyeNext);
            haveEye = true;
            eyeUnused = true;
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
        if (!warm) {
            VKFACE_TRY(warmUp(mouth.frame, haveEye ? eye : blankEye_));
            warm = true;
            mouth.arrivalNs = clock_.nowNs(); // the frame runs again now, as the first one
        }
        VKFACE_ASSIGN(bool more, process(mouth, haveEye ? eye : blankEye_));
        eyeUnused = false;
        if (!more) {
            break;
        }
    }
    return {};
}

const char* stateText(CameraState s) {
    switch (s) {
    case CameraState::Starting:
        return "starting";
    case CameraState::Streaming:
        return "streaming";
    case CameraState::Lost:
        return "LOST, reconnecting";
    case CameraState::Ended:
        return "ended";
    case CameraState::Failed:
        return "failed";
    }
    return "?";
}

void Run::maybeStatus(bool force) {
    if (!options_.status) {
        return;
    }
    const std::int64_t now = capture::monotonicNs(); // the status line is for people: wall time
    if (!force && now < nextStatusNs_) {
        return;
    }
    nextStatusNs_ = now + std::int64_t(options_.statusSeconds * 1e9);
    const double span = statusWallNs_ ? double(now - statusWallNs_) * 1e-9 : 0.0;
    const MailboxCounts mouth = mouthSlot_.counts();
    const MailboxCounts eye = eyeSlot_.counts();
    const std::uint64_t eyeRun = sources_.paced ? eye.taken : eyeProcessed_;
    std::string line = fmt::format("mouth {:5.1f} fps", span > 0 ? double(processed_ - statusProcessed_) / span : 0.0);
    if (sources_.paced) {
        line += fmt::format(" (dropped {}, {})", mouth.dropped(), stateText(mouthThread_.state.load()));
        if (sources_.eye) {
            line +=
                fmt::format(" | eye {:5.1f} fps (not run {}, {})", span > 0 ? double(eyeRun - statusEye_) / span : 0.0,
                            eye.superseded, stateText(eyeThread_.state.load()));
        }
    }
    const LatencySummary infer = inference_.recent();
    const LatencySummary render = render_.recent();
    const LatencySummary e2e = endToEnd_.recent();
    line += fmt::format(" | infer {:.1f} ms, render {:.1f} ms, {} {:.1f} ms", infer.medianMs, render.medianMs,
                        anySends_ ? "arrival to sent" : "arrival to sinks", e2e.medianMs);
    std::uint64_t sinkDrops = 0;
    for (const Sink& s : sinks_) {
        sinkDrops += s.queue->counts().dropped;
    }
    if (videoQueue_) {
        sinkDrops += videoQueue_->counts().dropped;
    }
    line += fmt::format(" | sink drops {}", sinkDrops);
    if (haveTruth_) {
        line += fmt::format(" | error {:.3f}", error_.summary().overall);
    }
    statusProcessed_ = processed_;
    statusEye_ = eyeRun;
    statusWallNs_ = now;
    options_.status(line);
}

RunSummary Run::summarize() {
    RunSummary s;
    s.device = stage_ ? stage_->device().describe() : std::string("none");
    s.notes = notes_;
    s.wallSeconds = double(capture::monotonicNs() - startWallNs_) * 1e-9;
    s.sourceSeconds = firstTimeNs_ ? double(lastTimeNs_ - *firstTimeNs_) * 1e-9 : 0.0;
    s.cpuSeconds = processCpuSeconds() - startCpu_;
    s.cores = std::max(1u, std::thread::hardware_concurrency());
    s.cpuShare = s.wallSeconds > 0 ? s.cpuSeconds / (s.wallSeconds * s.cores) : 0.0;

    s.mouth.name = "mouth";
    s.mouth.present = true;
    s.mouth.processed = processed_;
    s.mouth.mismatched = mismatched_;
    s.mouth.source = sources_.mouth->stats();
    s.eye.name = "eye";
    s.eye.present = sources_.eye != nullptr;
    if (sources_.paced) {
        const MailboxCounts m = mouthSlot_.counts();
        const MailboxCounts e = eyeSlot_.counts();
        s.mouth.arrived = m.arrived;
        s.mouth.superseded = m.superseded;
        s.mouth.late = m.late;
        s.eye.arrived = e.arrived;
        s.eye.processed = e.taken;
        s.eye.notRun = e.superseded;
    } else {
        s.mouth.arrived = mouthArrivedUnpaced_;
        s.eye.arrived = eyeArrivedUnpaced_;
        s.eye.notRun = eyeNotRun_;
        s.eye.processed = eyeArrivedUnpaced_ >= eyeNotRun_ ? std::min(eyeArrivedUnpaced_ - eyeNotRun_, processed_) : 0;
    }
    if (sources_.eye) {
        s.eye.source = sources_.eye->stats();
    }
    s.mouth.fps = s.wallSeconds > 0 ? double(s.mouth.processed) / s.wallSeconds : 0.0;
    s.eye.fps = s.wallSeconds > 0 ? double(s.eye.processed) / s.wallSeconds : 0.0;
    s.imuSamples = head_.samples();
    s.wait = wait_.summary();
    s.inference = inference_.summary();
    s.readback = readback_.summary();
    s.render = render_.summary();
    s.toSinks = toSinks_.summary();
    // The sinks drain first: the records still queued add their latencies when they are sent.
    for (Sink& sink : sinks_) {
        const Result<void> finished = sink.queue->finish();
        const SinkCounts c = sink.queue->counts();
        s.sinks.push_back({sink.queue->name(), c.written, c.dropped,
                           finished ? std::nullopt : std::optional<std::string>(finished.error().message)});
    }
    s.endToEnd = endToEnd_.summary();
    s.endToEndSent = anySends_;
    if (videoQueue_) {
        const Result<void> finished = videoQueue_->finish();
        const SinkCounts c = videoQueue_->counts();
        s.sinks.push_back({videoQueue_->name(), c.written, c.dropped,
                           finished ? std::nullopt : std::optional<std::string>(finished.error().message)});
    }
    if (haveTruth_) {
        s.error = error_.summary();
    }
    s.windowFrames = window_ ? window_->framesPresented() : 0;
    return s;
}

Result<RunSummary> Run::run(std::vector<std::unique_ptr<WeightSink>> sinks) {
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

} // namespace

Result<RunSummary> runPipeline(LiveSources& sources, std::vector<std::unique_ptr<WeightSink>> sinks,
                               const PipelineOptions& options, Controls& controls, const std::atomic<bool>& stop) {
    Run run(sources, options, controls, stop);
    return run.run(std::move(sinks));
}

} // namespace vkface::live
