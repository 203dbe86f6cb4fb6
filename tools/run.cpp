// vkface run: the main job. Cameras and IMU (or a recorded session, or the built-in synthetic user) in; the
// rig's weights out to a video of the avatar, a window, a weights CSV and VR apps over OSC; a status line
// while it runs and a summary at exit. With no arguments it plays a held-out synthetic user for 25 s and
// scores the weights against its known truth.
#include "capture/hid_api.hpp"
#include "capture/v4l2_api.hpp"
#include "core/files.hpp"
#include "live/models.hpp"
#include "live/pipeline.hpp"
#include "live/scripted_headset.hpp"
#include "live/stream_sinks.hpp"
#include "live/synthetic_source.hpp"
#include "rig/labels.hpp"
#include "tools/commands.hpp"

#include <fmt/format.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <unistd.h>

namespace vkface::tools {

namespace {

struct RunOptions {
    std::string replay;
    bool fast = false;
    bool scripted = false;
    bool bench = false;
    std::string mouthCamera, eyeCamera, imu;
    int subject = 0;
    double seconds = -1;            // -1: 25 for the synthetic user, else until the source ends
    std::string model;              // empty: models/ when it holds the three networks, else random weights
    std::string config = "shipped"; // what models/ ships; paper and small for comparison
    std::uint32_t seed = 1;
    std::string precision = "int8";
    std::string out; // a folder for the default outputs
    std::string video, csv, statsJson;
    bool noVideo = false, noBeside = false, window = false;
    std::string avatar = "reference", mapping, view = "front";
    int width = 640, height = 480;
    float alpha = 1, beta = 0;
    bool smoothing = false;
    bool quiet = false;
    bool noEyeQueue = false;
    // Network outputs, each sent only when its option is given (with or without an address).
    std::string babble, vrchat, udp, oscMapping, remap;
    CLI::Option *babbleOption = nullptr, *vrchatOption = nullptr, *udpOption = nullptr;
    double smoothingCutoff = 1.0, smoothingBeta = 0.5;
    bool forceUdp = false; // --bench sends the raw packet to loopback, where the latency is measured
};

// The network sinks and the output shaping, through stream/.
Result<void> addStreamOutputs(const RunOptions& o, std::vector<std::unique_ptr<live::WeightSink>>& sinks,
                              live::PipelineOptions& options) {
    live::StreamOutputs out;
    if (o.babbleOption->count()) {
        out.babble = o.babble;
    }
    if (o.vrchatOption->count()) {
        out.vrchat = o.vrchat;
    }
    if (o.udpOption->count() || o.forceUdp) {
        out.udp = o.udp;
    }
    out.oscMapping = o.oscMapping;
    VKFACE_TRY(live::addStreamSinks(out, sinks));
    VKFACE_ASSIGN(options.filter,
                  live::outputFilter({.remapFile = o.remap, .minCutoff = o.smoothingCutoff, .beta = o.smoothingBeta}));
    return {};
}

std::atomic<bool> gStop{false};
void onSignal(int) {
    gStop = true;
}

Result<live::LiveSources> openSources(const RunOptions& o, const GlobalOptions& global, bool& synthetic) {
    synthetic = false;
    if (!o.replay.empty()) {
        if (!o.mouthCamera.empty()) {
            return makeError("--replay and --mouth-camera are two sources; give one");
        }
        return live::openReplaySources(o.replay, o.fast);
    }
    if (o.scripted) {
        return live::openScriptedHeadset();
    }
    if (!o.mouthCamera.empty()) {
        if (o.fast) {
            return makeError("--fast is for recorded or synthetic input; cameras run at their own pace");
        }
        return live::openCameraSources({.mouth = o.mouthCamera, .eye = o.eyeCamera, .imu = o.imu},
                                       capture::kernelV4l2(), capture::systemHid());
    }
    synthetic = true;
    live::SyntheticOptions s;
    s.subject = std::uint32_t(o.subject);
    s.seconds = o.seconds < 0 ? 25.0 : o.seconds;
    s.paced = !o.fast;
    s.device.deviceSelector = global.device;
    return live::openSyntheticSources(s);
}

// --bench: what the run must sustain, checked against its summary.
void printBenchmark(const live::RunSummary& s, const RunOptions& o) {
    const double mouthTarget = 30, eyeTarget = 60;
    const std::uint64_t mouthDropped = s.mouth.superseded + s.mouth.late + s.mouth.source.dropped;
    fmt::print("\nbenchmark ({:.0f} s of scripted cameras through the V4L2 code, {} network, {} weights, avatar "
               "video {}x{} beside the mouth camera, raw UDP to loopback):\n",
               s.sourceSeconds, o.config, o.precision, o.width, o.height);
    fmt::print("  mouth camera at 30 fps: {:.1f} frames run per second, {} dropped: {}\n", s.mouth.fps, mouthDropped,
               mouthDropped == 0 && s.mouth.fps >= mouthTarget * 0.97 ? "sustained" : "NOT sustained");
    const std::uint64_t eyeDropped = s.eye.superseded + s.eye.late + s.eye.source.dropped;
    fmt::print("  eye camera at 60 fps: {:.1f} frames run per second, {} dropped: {}\n", s.eye.fps, eyeDropped,
               eyeDropped == 0 && s.eye.fps >= eyeTarget * 0.97 ? "sustained" : "NOT sustained");
    fmt::print("  end to end, frame arrival to weights sent: mouth median {:.2f} ms, p95 {:.2f} ms (target: median "
               "within 33 ms: {}); eye median {:.2f} ms, p95 {:.2f} ms\n",
               s.endToEnd.medianMs, s.endToEnd.p95Ms, s.endToEnd.medianMs <= 33.3 ? "met" : "NOT met",
               s.eyeEndToEnd.medianMs, s.eyeEndToEnd.p95Ms);
    fmt::print("  weights sent: {} records, {:.1f} per second (one per mouth or eye frame run)\n", s.records,
               s.runSeconds > 0 ? double(s.records) / s.runSeconds : 0.0);
    fmt::print("  stages (median): mouth step {:.2f} ms, eye step {:.2f} ms, weights to the host {:.2f} ms, render "
               "{:.2f} ms (its own thread; {} frames superseded)\n",
               s.inference.medianMs, s.eyeStep.medianMs, s.readback.medianMs, s.render.medianMs, s.renderSuperseded);
    fmt::print("  eye step on {}\n", s.eyePath);
    fmt::print("  cpu: {:.0f}% of the machine after the warm-up ({:.1f} s in {:.1f} s, {} cores; the machine's other "
               "load is not excluded)\n",
               100 * s.cpuShare, s.runCpuSeconds, s.runSeconds, s.cores);
}

// --bench checks what it timed: every frame run of either camera made a record, which reached the CSV (a row per
// instant: records of one time share a row) or was dropped by its queue, with weights in [0, 1].
Result<void> verifyBenchmark(const live::RunSummary& s, const std::string& csv) {
    // The labels reader checks that every weight is a number in [0, 1] and that frames and times increase.
    VKFACE_ASSIGN(rig::LabelTable rows, rig::readLabels(csv));
    const std::uint64_t written = s.sinks.empty() ? 0 : s.sinks.front().written;
    const std::uint64_t dropped = s.sinks.empty() ? 0 : s.sinks.front().dropped;
    if (s.records != s.mouth.processed + s.eye.processed || written + dropped != s.records) {
        return makeError(fmt::format("benchmark check failed: {} mouth and {} eye frames ran, {} weight records were "
                                     "made, the CSV sink wrote {} and dropped {}",
                                     s.mouth.processed, s.eye.processed, s.records, written, dropped));
    }
    if (rows.rows() == 0 || rows.rows() > written) {
        return makeError(fmt::format("benchmark check failed: {} has {} rows, the sink wrote {} records", csv,
                                     rows.rows(), written));
    }
    fmt::print("checked: {} records ({} mouth, {} eye frames), {} rows of weights in [0, 1] in {}\n", s.records,
               s.mouth.processed, s.eye.processed, rows.rows(), csv);
    return {};
}

Result<void> runLive(RunOptions o, const GlobalOptions& global) {
    if (o.bench) {
        o.scripted = true;
        if (o.seconds < 0) {
            o.seconds = 60;
        }
        if (o.out.empty()) {
            o.out = "vkface-bench";
        }
        o.forceUdp = o.udpOption->count() == 0;
    }
    live::ModelSpec spec;
    spec.config = o.config;
    spec.seed = o.seed;
    spec.model = !o.model.empty()                                ? o.model
                 : live::holdsModels(live::defaultModelFolder()) ? live::defaultModelFolder().string()
                                                                 : std::string("random");
    VKFACE_ASSIGN(live::LoadedNetworks first, live::loadNetworks(spec));
    fmt::print("model: {}\n", first.description);

    bool synthetic = false;
    VKFACE_ASSIGN(live::LiveSources sources, openSources(o, global, synthetic));
    fmt::print("input: {}\n", sources.description);

    // The embedded default writes its outputs to a folder; other sources write only what is asked for.
    if (o.out.empty() && synthetic) {
        o.out = "vkface-run";
    }
    if (!o.out.empty()) {
        std::error_code ec;
        std::filesystem::create_directories(o.out, ec);
        if (ec) {
            return makeError(fmt::format("cannot create the output folder {}: {}", o.out, ec.message()));
        }
        auto in = [&o](const char* name) { return (std::filesystem::path(o.out) / name).string(); };
        if (o.video.empty() && !o.noVideo) {
            o.video = in("avatar.mp4");
        }
        if (o.csv.empty()) {
            o.csv = in("weights.csv");
        }
        if (o.statsJson.empty()) {
            o.statsJson = in("summary.json");
        }
    }

    live::PipelineOptions options;
    options.device.deviceSelector = global.device;
    if (global.validation) {
        options.device.validation = Validation::Synchronization;
    }
    VKFACE_ASSIGN(options.precision, parsePrecision(o.precision));
    auto cached = std::make_shared<std::optional<face::FaceNetworks>>(std::move(first.networks));
    options.networks = [cached, spec]() -> Result<face::FaceNetworks> {
        if (*cached) {
            face::FaceNetworks n = std::move(**cached);
            cached->reset();
            return n;
        }
        VKFACE_ASSIGN(live::LoadedNetworks again, live::loadNetworks(spec));
        return std::move(again.networks);
    };
    options.render.avatar = o.avatar;
    options.render.mapping = o.mapping;
    VKFACE_ASSIGN(options.render.view, renderer::parseViewKind(o.view));
    options.render.width = std::uint32_t(o.width);
    options.render.height = std::uint32_t(o.height);
    options.video.path = o.noVideo ? std::string() : o.video;
    options.video.besideCamera = !o.noBeside;
    options.window = o.window;
    options.eyeApart = !o.noEyeQueue;
    options.seconds = synthetic ? 0.0 : std::max(0.0, o.seconds); // the synthetic source ends by itself
    const bool tty = isatty(fileno(stderr)) != 0;
    // The status line is for a person watching a terminal; redirected output gets the summary only.
    if (!o.quiet && tty) {
        options.status = [](const std::string& line) { fmt::print(stderr, "\r\033[K{}", line); };
    }
    options.say = [tty](const std::string& text) { fmt::print(stderr, "{}vkface: {}\n", tty ? "\r\033[K" : "", text); };

    std::vector<std::unique_ptr<live::WeightSink>> sinks;
    if (!o.csv.empty()) {
        VKFACE_ASSIGN(std::unique_ptr<live::WeightSink> csv, live::csvSink(o.csv));
        sinks.push_back(std::move(csv));
    }

    VKFACE_TRY(addStreamOutputs(o, sinks, options));
    for (const auto& sink : sinks) {
        fmt::print("output: {}\n", sink->name());
    }
    if (!options.video.path.empty()) {
        fmt::print("output: video {}{}\n", options.video.path.string(),
                   options.video.besideCamera ? " (avatar beside the mouth camera)" : "");
    }

    live::Controls controls({.alpha = o.alpha, .beta = o.beta}, o.smoothing);
    gStop = false;
    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
    Result<live::RunSummary> summary = live::runPipeline(sources, std::move(sinks), options, controls, gStop);
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    if (tty && !o.quiet) {
        fmt::print(stderr, "\n");
    }
    if (!summary) {
        return std::move(summary).error();
    }
    fmt::print("{}", live::formatSummary(*summary));
    if (o.bench) {
        VKFACE_TRY(verifyBenchmark(*summary, o.csv));
        printBenchmark(*summary, o);
    }
    if (first.random) {
        fmt::print("the weights are RANDOM (no trained model in models/ yet), so the error above is that of an "
                   "untrained network; give --model DIR for trained ones\n");
    }
    std::vector<std::string> wrote;
    if (!options.video.path.empty()) {
        wrote.push_back(options.video.path.string());
    }
    if (!o.csv.empty()) {
        wrote.push_back(o.csv);
    }
    if (!o.statsJson.empty()) {
        VKFACE_TRY(replaceFile(o.statsJson, live::summaryJson(*summary) + "\n"));
        wrote.push_back(o.statsJson);
    }
    if (!wrote.empty()) {
        fmt::print("wrote {}\n", fmt::join(wrote, ", "));
    }
    for (const live::SinkFigures& s : summary->sinks) {
        if (s.error) {
            return makeError(*s.error);
        }
    }
    return {};
}

void setupRun(CLI::App& cmd, GlobalOptions& global) {
    static RunOptions o;
    cmd.description("The main job: headset cameras and IMU (or a recording, or the built-in synthetic user) to the "
                    "avatar, a weights CSV and VR apps, live");
    auto* sources = cmd.add_option_group("sources", "where frames come from (default: the synthetic user)");
    sources->add_option("--replay", o.replay, "a recorded session folder (`vkface record`)");
    sources->add_flag("--fast", o.fast, "recorded or synthetic input as fast as it runs, every frame processed");
    sources->add_option("--mouth-camera", o.mouthCamera, "the mouth camera: /dev/videoN, part of its name, or auto");
    sources->add_option("--eye-camera", o.eyeCamera, "the eye camera (with --mouth-camera)");
    sources->add_option("--imu", o.imu, "the headset IMU: VID:PID[:N] in hex, or a hidraw path");
    sources->add_flag("--scripted-cameras", o.scripted,
                      "in-memory cameras (640x480 at 30 fps, 320x240 at 60 fps) through the V4L2 code, for "
                      "benchmarks");
    sources->add_option("--subject", o.subject, "which held-out synthetic subject")->capture_default_str();
    sources->add_option("--seconds", o.seconds,
                        "stop after this much input (default: 25 s of the synthetic user; "
                        "other sources until they end)");
    auto* model = cmd.add_option_group("model", "the networks");
    model->add_option("--model", o.model,
                      "a folder with mouth.onnx, neutral.onnx and eye.onnx, or 'random' "
                      "(default: models/ when it has them, else random)");
    model->add_option("--config", o.config, "random weights: shipped (the trained models' shape), paper or small")
        ->capture_default_str();
    model->add_option("--seed", o.seed, "random weights: the seed")->capture_default_str();
    model->add_option("--precision", o.precision, "fp32, fp16 or int8 weights on the device")->capture_default_str();
    auto* out = cmd.add_option_group("outputs", "where the weights go");
    out->add_option("--out", o.out,
                    "a folder for avatar.mp4, weights.csv and summary.json (default for the "
                    "synthetic user: vkface-run)");
    out->add_option("--video", o.video, "the avatar video (.mp4, .avi, .mkv)");
    out->add_flag("--no-video", o.noVideo, "no video");
    out->add_flag("--window", o.window,
                  "the avatar in a window too; keys: Up/Down alpha, Right/Left beta, S smoothing, C recenter, Q quit");
    out->add_flag("--no-beside", o.noBeside, "the avatar alone, without the mouth camera beside it");
    out->add_option("--csv", o.csv, "the weights CSV (frame,time,<shapes>,neutral)");
    out->add_option("--stats-json", o.statsJson, "the summary as JSON");
    out->add_option("--avatar", o.avatar, "'reference' or a .gltf/.glb avatar")->capture_default_str();
    out->add_option("--mapping", o.mapping, "a glTF avatar's target-name mapping (JSON)");
    out->add_option("--view", o.view, "front, mouth or eye")->capture_default_str();
    out->add_option("--width", o.width, "avatar render width")->capture_default_str()->check(CLI::Range(16, 4096));
    out->add_option("--height", o.height, "avatar render height")->capture_default_str()->check(CLI::Range(16, 4096));
    o.babbleOption = out->add_option("--osc-babble", o.babble,
                                     "OSC in the Babble form (VRCFaceTracking's Babble module) to [ADDR:]PORT "
                                     "(default 127.0.0.1:8888)")
                         ->expected(0, 1);
    o.vrchatOption = out->add_option("--osc-vrchat", o.vrchat,
                                     "OSC VRChat avatar parameters (/avatar/parameters/v2/...) to [ADDR:]PORT "
                                     "(default 127.0.0.1:9000)")
                         ->expected(0, 1);
    o.udpOption = out->add_option("--udp", o.udp,
                                  "the raw weights packet (`vkface view --listen`) to [ADDR:]PORT "
                                  "(default 127.0.0.1:9870)")
                      ->expected(0, 1);
    out->add_option("--osc-mapping", o.oscMapping, "a JSON file changing the OSC addresses");
    auto* controls = cmd.add_option_group("controls", "the output's controls");
    controls->add_option("--remap", o.remap, "per-shape range remap, a JSON file {\"jawOpen\": [0.05, 0.7], ...}");
    controls->add_option("--smoothing-cutoff", o.smoothingCutoff, "One Euro minimum cutoff, Hz")->capture_default_str();
    controls->add_option("--smoothing-beta", o.smoothingBeta, "One Euro speed coefficient")->capture_default_str();
    controls->add_option("--alpha", o.alpha, "the gate's alpha (Eq. 6)")->capture_default_str();
    controls->add_option("--beta", o.beta, "the gate's beta (Eq. 6)")->capture_default_str();
    controls->add_flag("--smoothing", o.smoothing, "One Euro smoothing of the output (off by default)");
    cmd.add_flag("--bench", o.bench,
                 "benchmark: 60 s (or --seconds) of scripted cameras, video and raw UDP, checked, then the rates, "
                 "latencies and CPU share against the targets");
    cmd.add_flag("--quiet", o.quiet, "no status line");
    cmd.add_flag("--no-eye-queue", o.noEyeQueue,
                 "the eye's network on the renderer's queue (default: on a second queue of the device, or a second "
                 "device where it has one queue, so that it does not wait behind renders)");
    cmd.callback([&global] {
        if (Result<void> r = runLive(o, global); !r) {
            fail(r.error().message);
        }
    });
}

} // namespace

VKFACE_COMMAND(run, setupRun);

} // namespace vkface::tools
