// Each frame's stages: the mouth step and its outputs, the eye step, the render; a lost device replaced.
#include "live/pipeline_run.hpp"

#include <fmt/format.h>

#include <algorithm>

namespace vkface::live {

namespace {

using FaceCamera = face::FaceModel::Camera;

} // namespace

Result<bool> PipelineRun::onDevice(PipelineStage stage, std::uint64_t frame,
                                   const std::function<Result<void>()>& work) {
    Result<void> done;
    std::uint64_t generation = 0;
    {
        StageGuard::Use use(guard_);
        generation = use.generation();
        if (!stage_) {
            return makeError("the run has no device left (an earlier stage failed to replace a lost one)");
        }
        if (options_.injectFault) {
            done = options_.injectFault(stage, frame);
        }
        if (done) {
            done = work();
        }
    }
    if (done) {
        ranOnDevice_ = true;
        return true;
    }
    if (!isDeviceLost(done.error())) {
        return std::move(done).error();
    }
    const Error lost = std::move(done).error();
    VKFACE_TRY(guard_.replace(generation, [&] { return replaceDevice(lost); }));
    return false;
}

Result<void> PipelineRun::replaceDevice(const Error& lost) {
    const std::string was = stage_->device().describe();
    ++deviceLosses_;
    // A fresh lavapipe device lost before it ran a single stage: lavapipe itself fails, and the run stops rather
    // than loop.
    if (deviceLosses_ > 1 && !ranOnDevice_.load()) {
        stage_.reset();
        return Error(lost).context(
            fmt::format("the device was lost {} times in this run, the last time before it ran anything; giving up",
                        deviceLosses_));
    }
    ranOnDevice_ = false;
    const std::optional<DeviceStage::Layouts> layouts = stage_->layouts();
    stage_.reset();
    DeviceOptions cpu = deviceOptions_;
    cpu.deviceSelector = kLavapipeSelector;
    VKFACE_ASSIGN(stage_, DeviceStage::create(cpu, options_, avatar_ ? &*avatar_ : nullptr, window_.get()));
    if (layouts) {
        VKFACE_TRY(stage_->ensureModel(layouts->mouth, layouts->eye));
        // Each step run once here, alone (recording its commands), on blank frames: until each camera's next
        // frame, its weights are a blank frame's.
        face::FaceModel& model = stage_->model();
        const std::vector<std::uint8_t> mouth(layouts->mouth.byteOffset + layouts->mouth.bytes(), 0);
        const std::vector<std::uint8_t> eye(layouts->eye.byteOffset + layouts->eye.bytes(), 0);
        VKFACE_TRY(model.setMouthFrame(mouth));
        VKFACE_TRY(model.stepMouth());
        VKFACE_TRY(model.setEyeFrame(eye));
        VKFACE_TRY(model.stepEye());
        model.resetHistory(FaceCamera::Mouth);
        model.resetHistory(FaceCamera::Eye);
    }
    // The new model's histories start with the next frames.
    mouthHistory_.restart();
    eyeHistory_.restart();
    eyeApart_ = stage_->eyeApart();
    const std::string note =
        fmt::format("the device {} was lost ({}); going on with a fresh lavapipe device ({}), Mesa's CPU driver; the "
                    "eye step on {}",
                    was, lost.message, stage_->device().describe(), stage_->eyePath());
    say(note);
    notes_.push_back(note);
    return {};
}

Result<bool> PipelineRun::mouthFrame(const ArrivedFrame& mouth, bool renderNow) {
    const capture::Frame& frame = mouth.frame;
    if (!firstTimeNs_) {
        firstTimeNs_ = frame.timeNs;
    }
    const double t = double(frame.timeNs - *firstTimeNs_) * 1e-9;
    if (options_.seconds > 0 && t >= options_.seconds) {
        return false;
    }
    bool fits = false;
    std::vector<float> weights;
    float logit = 0;
    std::int64_t t0 = 0, t1 = 0, t2 = 0;
    std::optional<InferenceFirst::Step> turn(std::in_place, turns_); // ahead of the render, until the step is done
    VKFACE_ASSIGN(const bool ran, onDevice(PipelineStage::Mouth, processed_, [&]() -> Result<void> {
                      if (!stage_->fitsMouth(frame)) {
                          return {};
                      }
                      fits = true;
                      VKFACE_TRY(applyGate(*stage_, controls_));
                      face::FaceModel& model = stage_->model();
                      if (mouthHistory_.startsAfresh(frame.timeNs)) {
                          model.resetHistory(FaceCamera::Mouth);
                      }
                      t0 = clock_.nowNs();
                      VKFACE_TRY(model.setMouthFrame(frame.pixels));
                      VKFACE_TRY(model.stepMouth());
                      t1 = clock_.nowNs();
                      face::FaceModel::MouthOutput out = model.mouthOutput();
                      weights = std::move(out.weights);
                      logit = out.logit;
                      t2 = clock_.nowNs();
                      return {};
                  }));
    turn.reset();
    if (!ran) {
        return true; // this frame is lost with the device; the next one runs on lavapipe
    }
    if (!fits) {
        ++mismatched_; // a camera that came back in another mode
        return true;
    }
    lastTimeNs_ = frame.timeNs;

    const ops::GateControls gate = controls_.gate();
    const bool neutral = gate.alpha * (logit + gate.beta) < 0.0f; // sigmoid(alpha (psi_N + beta)) < 1/2
    VKFACE_CHECK(weights.size() == rig::kShapeCount);
    const std::int64_t t3 = clock_.nowNs();
    const WeightOutput::Sent sent =
        output_->mouth(weights, neutral, frame.timeNs, mouth.arrivalNs, controls_.smoothing());
    if (!anySends_) {
        endToEnd_.add(clock_.nowNs() - mouth.arrivalNs);
    }
    if (sources_.truth) {
        if (std::optional<RigWeights> truth = sources_.truth(frame.timeNs)) {
            std::lock_guard lock(truthMutex_);
            truthError_.add(sent.record.weights, *truth);
            haveTruth_ = true;
        }
    }
    toSinks_.add(t3 - mouth.arrivalNs);
    wait_.add(t0 - mouth.arrivalNs);
    inference_.add(t1 - t0);
    readback_.add(t2 - t1);
    if (renders_ || shows_) {
        RenderJob job;
        job.frame = processed_;
        job.head = head_.at(sources_, frame.timeNs, controls_.takeRecenter());
        if (sent.shaped) {
            job.hostWeights = sent.record.weights;
        }
        if (renders_ && options_.video.besideCamera) {
            job.camera = frame; // a copy: the camera's buffer goes back to its thread
        }
        if (renderNow) {
            VKFACE_TRY(render(job));
        } else {
            renderJobs_.put(std::move(job));
        }
    }
    ++processed_;
    return true;
}

Result<void> PipelineRun::eyeFrame(const ArrivedFrame& eye) {
    bool fits = false;
    std::int64_t t0 = 0, t1 = 0;
    std::array<float, 7> weights{};
    // Ahead of the render: on a shared queue so that the step does not wait behind a render; on a path of its own
    // so that a render starts after a running eye step rather than beside it (on lavapipe both run on the CPU
    // driver's threads and the 2 cores: beside a render an eye step's p99 was 15 ms against 4 - 5, BENCHMARKS.md).
    // Only a running step holds the render back, not a waiting eye frame: the render must still fit between them.
    std::optional<InferenceFirst::Step> turn(std::in_place, turns_);
    VKFACE_ASSIGN(const bool ran, onDevice(PipelineStage::Eye, eyeProcessed_, [&]() -> Result<void> {
                      if (!stage_->fitsEye(eye.frame)) {
                          return {};
                      }
                      fits = true;
                      face::FaceModel& model = stage_->model();
                      if (eyeHistory_.startsAfresh(eye.frame.timeNs)) {
                          model.resetHistory(FaceCamera::Eye);
                      }
                      t0 = clock_.nowNs();
                      VKFACE_TRY(model.setEyeFrame(eye.frame.pixels));
                      VKFACE_TRY(model.stepEye());
                      weights = model.eyeOutput();
                      t1 = clock_.nowNs();
                      return {};
                  }));
    turn.reset();
    if (!ran) {
        return {};
    }
    if (!fits) {
        ++eyeMismatched_;
        return {};
    }
    eyeStep_.add(t1 - t0);
    output_->eye(weights, eye.frame.timeNs, eye.arrivalNs, controls_.smoothing());
    if (!anySends_) {
        eyeEndToEnd_.add(clock_.nowNs() - eye.arrivalNs);
    }
    ++eyeProcessed_;
    return {};
}

Result<void> PipelineRun::render(RenderJob& job) {
    const std::int64_t t0 = clock_.nowNs();
    std::optional<renderer::Image> image;
    const RigWeights* host = job.hostWeights ? &*job.hostWeights : nullptr;
    VKFACE_ASSIGN(const bool ran, onDevice(PipelineStage::Render, rendered_, [&]() -> Result<void> {
                      if (renders_) {
                          VKFACE_ASSIGN(image, stage_->render(job.head, host));
                      }
                      if (shows_) {
                          VKFACE_TRY(stage_->show(job.head, host));
                      }
                      return {};
                  }));
    if (!ran) {
        return {};
    }
    render_.add(clock_.nowNs() - t0);
    ++rendered_;
    if (image && videoQueue_) {
        videoQueue_->offer(VideoFrame{std::move(*image), std::move(job.camera)});
    }
    return {};
}

} // namespace vkface::live
