// The summary `vkface run` prints at exit, and the same figures as JSON (--stats-json).
#include "live/pipeline.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace vkface::live {

namespace {

std::string latency(const LatencySummary& l) {
    if (l.count == 0) {
        return "no samples";
    }
    return fmt::format("median {:.2f} ms, p95 {:.2f} ms, max {:.2f} ms ({} frames)", l.medianMs, l.p95Ms, l.maxMs,
                       l.count);
}

std::string stream(const StreamFigures& s, bool paced) {
    if (!s.present) {
        return fmt::format("  {:6} none (the eye network saw a blank frame)\n", s.name);
    }
    std::string text = fmt::format("  {:6} {} arrived, {} run ({:.1f} per second after the warm-up)", s.name, s.arrived,
                                   s.processed, s.fps);
    if (paced) {
        text += fmt::format(", dropped {} ({} superseded by a newer frame, {} late)", s.superseded + s.late,
                            s.superseded, s.late);
    }
    if (s.restarts > 0) {
        text += fmt::format(", history restarted {} times (after gaps)", s.restarts);
    }
    if (s.mismatched > 0) {
        text += fmt::format(", {} of another size than the first (skipped)", s.mismatched);
    }
    text += fmt::format("; the source lost {}, {} gaps, {} reconnects\n", s.source.dropped, s.source.gaps,
                        s.source.reconnects);
    return text;
}

nlohmann::json latencyJson(const LatencySummary& l) {
    return {{"count", l.count}, {"median_ms", l.medianMs}, {"p95_ms", l.p95Ms}, {"max_ms", l.maxMs}};
}

nlohmann::json streamJson(const StreamFigures& s) {
    return {{"present", s.present},
            {"arrived", s.arrived},
            {"processed", s.processed},
            {"superseded", s.superseded},
            {"late", s.late},
            {"restarts", s.restarts},
            {"mismatched", s.mismatched},
            {"fps", s.fps},
            {"source_dropped", s.source.dropped},
            {"gaps", s.source.gaps},
            {"reconnects", s.source.reconnects}};
}

} // namespace

std::string formatSummary(const RunSummary& s) {
    const bool paced = s.mouth.superseded + s.mouth.late > 0 || s.mouth.arrived != s.mouth.processed;
    std::string text =
        fmt::format("summary: {:.1f} s of input in {:.1f} s on {}\n", s.sourceSeconds, s.wallSeconds, s.device);
    if (!s.eyePath.empty()) {
        text += "  eye step on " + s.eyePath + "\n";
    }
    for (const std::string& note : s.notes) {
        text += "  note: " + note + "\n";
    }
    text += stream(s.mouth, paced) + stream(s.eye, paced);
    if (s.imuSamples > 0) {
        text += fmt::format("  imu    {} samples through the orientation filter\n", s.imuSamples);
    }
    text += "latency per mouth frame:\n";
    text += "  waiting for inference   " + latency(s.wait) + "\n";
    text += "  mouth step (upload, preprocessing, networks, gate) " + latency(s.inference) + "\n";
    text += "  weights to the host     " + latency(s.readback) + "\n";
    text += "  avatar render           " + latency(s.render) +
            (s.renderSuperseded > 0 ? fmt::format(", {} superseded by a newer frame", s.renderSuperseded) : "") +
            (s.renderYields > 0
                 ? fmt::format("; waited for inference {} times ({} at the limit)", s.renderYields, s.renderYieldLimits)
                 : "") +
            "\n";
    text += fmt::format("  end to end, arrival to {} {}\n", s.endToEndSent ? "weights sent" : "weights at the sinks",
                        latency(s.endToEnd));
    text += "latency per eye frame:\n";
    text += "  eye step (upload, preprocessing, network) " + latency(s.eyeStep) + "\n";
    text += fmt::format("  end to end, arrival to {} {}\n", s.endToEndSent ? "weights sent" : "weights at the sinks",
                        latency(s.eyeEndToEnd));
    text += fmt::format("weights: {} records (one per frame run, mouth or eye)\n", s.records);
    for (const SinkFigures& sink : s.sinks) {
        text += fmt::format("  {}: {} written, {} dropped{}\n", sink.name, sink.written, sink.dropped,
                            sink.error ? "; FAILED: " + *sink.error : std::string());
    }
    text +=
        fmt::format("cpu: {:.1f} s ({:.1f} s in the {:.1f} s after the warm-up: {:.0f}% of the machine, {} cores)\n",
                    s.cpuSeconds, s.runCpuSeconds, s.runSeconds, 100.0 * s.cpuShare, s.cores);
    if (s.error) {
        text += fmt::format("mean absolute error against the synthetic truth over {} frames: {}\n", s.error->frames,
                            describeError(*s.error));
    }
    return text;
}

std::string summaryJson(const RunSummary& s) {
    nlohmann::json j;
    j["device"] = s.device;
    j["eye_path"] = s.eyePath;
    j["notes"] = s.notes;
    j["device_losses"] = s.deviceLosses;
    j["wall_seconds"] = s.wallSeconds;
    j["source_seconds"] = s.sourceSeconds;
    j["cpu_seconds"] = s.cpuSeconds;
    j["cpu_share"] = s.cpuShare;
    j["run_seconds"] = s.runSeconds;
    j["run_cpu_seconds"] = s.runCpuSeconds;
    j["cores"] = s.cores;
    j["mouth"] = streamJson(s.mouth);
    j["eye"] = streamJson(s.eye);
    j["imu_samples"] = s.imuSamples;
    j["latency"] = {{"wait", latencyJson(s.wait)},
                    {"inference", latencyJson(s.inference)},
                    {"eye_step", latencyJson(s.eyeStep)},
                    {"readback", latencyJson(s.readback)},
                    {"render", latencyJson(s.render)},
                    {"render_superseded", s.renderSuperseded},
                    {"render_yields", s.renderYields},
                    {"render_yield_limits", s.renderYieldLimits},
                    {"to_sinks", latencyJson(s.toSinks)},
                    {"end_to_end", latencyJson(s.endToEnd)},
                    {"eye_end_to_end", latencyJson(s.eyeEndToEnd)},
                    {"end_to_end_sent", s.endToEndSent}};
    j["records"] = s.records;
    nlohmann::json sinks = nlohmann::json::array();
    for (const SinkFigures& sink : s.sinks) {
        sinks.push_back({{"name", sink.name},
                         {"written", sink.written},
                         {"dropped", sink.dropped},
                         {"error", sink.error ? nlohmann::json(*sink.error) : nlohmann::json()}});
    }
    j["sinks"] = sinks;
    j["window_frames"] = s.windowFrames;
    if (s.error) {
        nlohmann::json groups;
        for (rig::Group g : {rig::Group::Speech, rig::Group::Tongue, rig::Group::FacsMouth, rig::Group::Eye}) {
            groups[rig::groupName(g)] = s.error->group[static_cast<std::size_t>(g)];
        }
        j["error"] = {{"frames", s.error->frames}, {"overall", s.error->overall}, {"groups", groups}};
    }
    return j.dump(2);
}

} // namespace vkface::live
