// The status line while `vkface run` runs, and the summary of the run (printed by summary.cpp).
#include "live/pipeline_run.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <thread>

namespace vkface::live {

void PipelineRun::maybeStatus(bool force) {
    if (!options_.status) {
        return;
    }
    const std::int64_t now = capture::monotonicNs(); // the status line is for people: wall time
    if (!force && now < nextStatusNs_) {
        return;
    }
    nextStatusNs_ = now + std::int64_t(options_.statusSeconds * 1e9);
    const double span = statusWallNs_ ? double(now - statusWallNs_) * 1e-9 : 0.0;
    const std::uint64_t processed = processed_.load(), eyeRun = eyeProcessed_.load();
    auto rate = [span](std::uint64_t n) { return span > 0 ? double(n) / span : 0.0; };
    std::string line = fmt::format("mouth {:5.1f} fps", rate(processed - statusProcessed_));
    if (sources_.paced) {
        line +=
            fmt::format(" (dropped {}, {})", mouthSlot_.counts().dropped(), cameraStateText(mouthThread_.state.load()));
    }
    if (sources_.eye) {
        line += fmt::format(" | eye {:5.1f} fps", rate(eyeRun - statusEye_));
        if (sources_.paced) {
            line +=
                fmt::format(" (dropped {}, {})", eyeSlot_.counts().dropped(), cameraStateText(eyeThread_.state.load()));
        }
    }
    const LatencySummary infer = inference_.recent();
    const LatencySummary eye = eyeStep_.recent();
    const LatencySummary render = render_.recent();
    const LatencySummary e2e = endToEnd_.recent();
    const LatencySummary eyeE2e = eyeEndToEnd_.recent();
    line += fmt::format(" | mouth step {:.1f} ms, eye step {:.1f} ms, render {:.1f} ms, {} {:.1f} ms (eye {:.1f} ms)",
                        infer.medianMs, eye.medianMs, render.medianMs,
                        anySends_ ? "arrival to sent" : "arrival to sinks", e2e.medianMs, eyeE2e.medianMs);
    std::uint64_t sinkDrops = 0;
    for (const Sink& s : sinks_) {
        sinkDrops += s.queue->counts().dropped;
    }
    if (videoQueue_) {
        sinkDrops += videoQueue_->counts().dropped;
    }
    line += fmt::format(" | sink drops {}", sinkDrops);
    {
        std::lock_guard lock(truthMutex_);
        if (haveTruth_) {
            line += fmt::format(" | error {:.3f}", truthError_.summary().overall);
        }
    }
    statusProcessed_ = processed;
    statusEye_ = eyeRun;
    statusWallNs_ = now;
    options_.status(line);
}

RunSummary PipelineRun::summarize() {
    RunSummary s;
    s.device = stage_ ? stage_->device().describe() : std::string("none");
    s.eyePath = stage_ ? stage_->eyePath() : std::string();
    s.notes = notes_;
    s.deviceLosses = deviceLosses_;
    s.wallSeconds = double(capture::monotonicNs() - startWallNs_) * 1e-9;
    s.sourceSeconds = firstTimeNs_ ? double(lastTimeNs_ - *firstTimeNs_) * 1e-9 : 0.0;
    s.cpuSeconds = processCpuSeconds() - startCpu_;
    s.cores = std::max(1u, std::thread::hardware_concurrency());
    if (runWallNs_ != 0) {
        s.runSeconds = double(capture::monotonicNs() - runWallNs_) * 1e-9;
        s.runCpuSeconds = processCpuSeconds() - runCpu_;
    }
    s.cpuShare = s.runSeconds > 0 ? s.runCpuSeconds / (s.runSeconds * s.cores) : 0.0;

    s.mouth.name = "mouth";
    s.mouth.present = true;
    s.mouth.processed = processed_;
    s.mouth.mismatched = mismatched_;
    s.mouth.restarts = mouthHistory_.resets();
    s.mouth.source = sources_.mouth->stats();
    s.eye.name = "eye";
    s.eye.present = sources_.eye != nullptr;
    s.eye.processed = s.eye.present ? eyeProcessed_.load() : 0;
    s.eye.mismatched = eyeMismatched_;
    s.eye.restarts = s.eye.present ? eyeHistory_.resets() : 0;
    if (sources_.paced) {
        const MailboxCounts m = mouthSlot_.counts();
        const MailboxCounts e = eyeSlot_.counts();
        s.mouth.arrived = m.arrived;
        s.mouth.superseded = m.superseded;
        s.mouth.late = m.late;
        s.eye.arrived = e.arrived;
        s.eye.superseded = e.superseded;
        s.eye.late = e.late;
    } else {
        s.mouth.arrived = mouthArrivedUnpaced_;
        s.eye.arrived = eyeArrivedUnpaced_;
    }
    if (sources_.eye) {
        s.eye.source = sources_.eye->stats();
    }
    s.mouth.fps = s.runSeconds > 0 ? double(s.mouth.processed) / s.runSeconds : 0.0;
    s.eye.fps = s.runSeconds > 0 ? double(s.eye.processed) / s.runSeconds : 0.0;
    s.imuSamples = head_.samples();
    s.wait = wait_.summary();
    s.inference = inference_.summary();
    s.eyeStep = eyeStep_.summary();
    s.readback = readback_.summary();
    s.render = render_.summary();
    s.renderSuperseded = renderJobs_.superseded() + renderReplaced_;
    s.renderYields = turns_.waits();
    s.renderYieldLimits = turns_.timeouts();
    s.toSinks = toSinks_.summary();
    // The sinks drain first: the records still queued add their latencies when they are sent.
    for (Sink& sink : sinks_) {
        const Result<void> finished = sink.queue->finish();
        const SinkCounts c = sink.queue->counts();
        s.sinks.push_back({sink.queue->name(), c.written, c.dropped,
                           finished ? std::nullopt : std::optional<std::string>(finished.error().message)});
    }
    s.endToEnd = endToEnd_.summary();
    s.eyeEndToEnd = eyeEndToEnd_.summary();
    s.records = output_ ? output_->records() : 0;
    s.endToEndSent = anySends_;
    if (videoQueue_) {
        const Result<void> finished = videoQueue_->finish();
        const SinkCounts c = videoQueue_->counts();
        s.sinks.push_back({videoQueue_->name(), c.written, c.dropped,
                           finished ? std::nullopt : std::optional<std::string>(finished.error().message)});
    }
    if (haveTruth_) {
        s.error = truthError_.summary();
    }
    s.windowFrames = window_ ? window_->framesPresented() : 0;
    return s;
}

} // namespace vkface::live
