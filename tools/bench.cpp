// vkface bench: one network (or a whole frame of the three, --all-networks) on the device, its outputs
// checked against OpenCV's DNN module running the same ONNX model, then timed: whole-network latency,
// per-kernel timings with the roofline, device memory, and OpenCV's latency on the same input. A build without
// OpenCV (the GPU bundle) checks against the double-precision CPU reference and times no peer.
#include "engine/network.hpp"
#include "engine/onnx.hpp"
#include "engine/tuning.hpp"
#include "face/face_model.hpp"
#include "tools/commands.hpp"
#include "tools/lib/bench_report.hpp"
#include "tools/lib/opencv_dnn.hpp"
#include "tools/lib/progress.hpp"
#include "tools/lib/reference_check.hpp"
#include "tools/options.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <random>
#include <set>

namespace vkface::tools {

namespace {

struct BenchOptions {
    std::string model;
    std::string config = "paper";
    std::string network = "mouth";
    std::string precision = "int8";
    std::string trace;
    std::size_t runs = 30;
    std::size_t warmup = 5;
    std::uint32_t seed = 1;
    bool allNetworks = false;
    bool remeasure = false;
    bool tune = false;
    bool untuned = false;
    std::uint32_t tuneRuns = 15;
    bool verbose = false; // the global --verbose: every candidate tiling's line while tuning
};

// Outputs of the same model from vkface and OpenCV agree to this fraction of the output's scale.
double tolerance(Precision p) {
    switch (p) {
    case Precision::Fp32:
        return 1e-4;
    case Precision::Fp16:
        return 2e-2;
    case Precision::Int8:
        return 5e-2;
    }
    return 0;
}

std::vector<float> randomValues(std::size_t n, std::uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> dist(0.0f, 1.0f);
    std::vector<float> v(n);
    for (float& x : v) {
        x = dist(rng);
    }
    return v;
}

// What the outputs are checked against: OpenCV DNN on the exported ONNX model, or, where this build has no
// OpenCV, the double-precision CPU reference on the same graph (then no peer latency is measured).
struct Peer {
    const graph::Graph* graph = nullptr;
    std::unique_ptr<OpenCvNetwork> opencv;

    static Result<Peer> create(const graph::Graph& g) {
        Peer p;
        p.graph = &g;
        if (OpenCvNetwork::available()) {
            VKFACE_ASSIGN(std::vector<std::byte> onnx, exportOnnx(g));
            VKFACE_ASSIGN(OpenCvNetwork net, OpenCvNetwork::fromOnnx(onnx));
            p.opencv = std::make_unique<OpenCvNetwork>(std::move(net));
        }
        return p;
    }
    Result<std::map<std::string, HostTensor>> run(const std::map<std::string, HostTensor>& inputs,
                                                  const std::vector<std::string>& outputs) {
        return opencv ? opencv->run(inputs, outputs) : runCpuReference(*graph, inputs, outputs);
    }
    static std::string name() {
        return OpenCvNetwork::available() ? "OpenCV DNN" : "the CPU reference (double precision; no OpenCV here)";
    }
};

constexpr const char* kNoPeer = "OpenCV DNN: not available in this build (the GPU bundle has no OpenCV), so no peer "
                                "latency; the outputs were checked against the CPU reference above";

void printHeader(const DeviceContext& device, const Roofline& roofline) {
    fmt::print("device: {}\n", device.describe());
    fmt::print("roofline ({}): fp32 {:.1f} GFLOP/s, fp16 {:.1f} GFLOP/s, read {:.2f} GB/s (storage buffers {:.2f}, "
               "texel buffers {:.2f}), dispatch {:.1f} us\n",
               roofline.fromCache ? "cached" : "measured now", roofline.fp32Gflops, roofline.fp16Gflops,
               roofline.readGBps, roofline.storageReadGBps, roofline.texelReadGBps, roofline.dispatchUs);
}

void printTimings(const ProfiledTiming& t, std::size_t warmup) {
    if (!t.rows.empty()) {
        fmt::print("\n{}\n", kernelTable(t.rows));
    }
    fmt::print("whole network: median {:.3f} ms (min {:.3f}, max {:.3f}) over {} runs after {} warm-up\n",
               t.plain.medianMs, t.plain.minMs, t.plain.maxMs, t.plain.runs, warmup);
    if (t.profiled.runs > 0) {
        fmt::print("with per-kernel timestamps: median {:.3f} ms (profiling overhead {:+.1f}%; none when off: the "
                   "plain recording has no queries)\n",
                   t.profiled.medianMs, 100.0 * (t.profiled.medianMs / t.plain.medianMs - 1.0));
    }
}

// The device's cached tunings, unless --untuned; a cache that cannot be read is reported and left out.
std::optional<Tunings> cachedTunings(const DeviceContext& device, const BenchOptions& o) {
    if (o.untuned) {
        return std::nullopt;
    }
    Result<std::optional<Tunings>> cached = loadTunings(device);
    if (!cached) {
        fmt::print(stderr, "warning: {}\n", cached.error().message);
        return std::nullopt;
    }
    return std::move(cached).value();
}

// Builds the workload (the network, the frame) with the rules and with `tunings`, for confirmInPlace.
using WorkloadPair = std::function<Result<TimeWorkload>(const Tunings& tunings)>;

// The rows of one profiled run of `body`: label -> median microseconds.
Result<LayerTimes> layerTimes(DeviceContext& device, const Roofline& roofline,
                              const std::function<Result<void>(Recorder&)>& body) {
    VKFACE_ASSIGN(ProfiledTiming t, profileCommands(device, "tuning in place", 2, 10, roofline, body));
    LayerTimes times;
    for (const KernelRow& row : t.rows) {
        times[row.stats.info.label] += row.stats.medianNs / 1000.0;
    }
    return times;
}

// --tune: each distinct layer timed alone with candidate tilings (a progress line on a terminal; with --verbose
// a line per candidate on stderr), the winners confirmed in
// place (the whole workload with the rules and with them, in turns), merged into the device's cache and saved;
// the tables go to stdout.
Result<void> tuneLayers(DeviceContext& device, const std::vector<TunableLayer>& all, std::optional<Tunings>& tunings,
                        const BenchOptions& o, const WorkloadPair& workload) {
    std::vector<TunableLayer> layers;
    std::set<std::string> keys;
    for (const TunableLayer& l : all) {
        if (keys.insert(tuningKey(l)).second) {
            layers.push_back(l);
        }
    }
    TuningOptions options;
    options.runs = o.tuneRuns;
    options.seed = o.seed;
    Progress progress("tuning", layers.size(), "layers");
    std::size_t done = 0;
    options.progress = [&](const std::string& line) {
        if (o.verbose) {
            progress.finish();
            fmt::print(stderr, "  tuning {}\n", line);
        }
        progress.update(done, line);
    };
    if (!tunings) {
        tunings.emplace();
    }
    fmt::print("\ntuning {} layers alone on this device ({} runs per tiling, a tiling kept where {:.0f}% faster than "
               "the best before it, every output checked against the rule's, the best timed against the rule in "
               "alternated rounds):\n",
               layers.size(), options.runs, 100 * options.minGain);
    fmt::print("{:<50} {:<28} {:>10} {:<28} {:>10} {:>7} {:>6}\n", "layer", "rule tiling", "rule us", "best tiling",
               "best us", "gain", "tried");
    std::vector<LayerTuning> results;
    for (const TunableLayer& layer : layers) {
        progress.update(done, layer.name);
        VKFACE_ASSIGN(LayerTuning t, tuneLayer(device, layer, options));
        progress.finish(); // the table's row starts at the left
        ++done;
        fmt::print("{:<50} {:<28} {:>10.1f} {:<28} {:>10.1f} {:>6.0f}% {:>6}{}\n", layer.name, t.ruleTiling,
                   t.entry.ruleMicroseconds, t.tunedTiling, t.entry.microseconds,
                   100.0 * (1.0 - t.entry.microseconds / t.entry.ruleMicroseconds), t.candidates,
                   t.rejected ? fmt::format(" ({} rejected)", t.rejected) : std::string());
        results.push_back(std::move(t));
    }
    progress.update(done, "confirming in place");
    Tunings candidate = *tunings;
    for (const LayerTuning& t : results) {
        candidate.entries[t.key] = t.entry;
    }
    VKFACE_ASSIGN(TimeWorkload time, workload(candidate));
    VKFACE_ASSIGN(std::vector<InPlaceCheck> checks, confirmInPlace(results, all, time, options));
    progress.finish();
    if (!checks.empty()) {
        fmt::print("\nin place: the whole workload with the rules and with the best tilings, {} alternated rounds; a "
                   "tiling kept where its layer's rows won {} of them and by {:.0f}% on the medians:\n",
                   checks.front().rounds, checks.front().rounds - 1, 100 * options.minGain);
        fmt::print("{:<50} {:>10} {:>10} {:>6}  {}\n", "layer", "rule us", "best us", "won", "kept");
        for (const InPlaceCheck& c : checks) {
            fmt::print("{:<50} {:>10.1f} {:>10.1f} {:>3} of {}  {}\n", c.name, c.ruleUs, c.tunedUs, c.wins, c.rounds,
                       c.kept ? "yes" : "no (the rule stays)");
        }
    } else {
        fmt::print("the rules were the best tilings of every layer\n");
    }
    for (const LayerTuning& t : results) {
        tunings->entries[t.key] = t.entry;
    }
    const std::filesystem::path path = tuningsPath(device);
    if (path.empty()) {
        fmt::print("tunings not saved: the cache folder is off (VKFACE_CACHE_DIR=none); used for this run only\n");
        return {};
    }
    VKFACE_TRY(saveTunings(device, *tunings, path));
    fmt::print("tunings saved: {}\n", path.string());
    return {};
}

void printTilings(std::size_t tuned, std::size_t layers, const DeviceContext& device, const BenchOptions& o) {
    if (tuned > 0) {
        const std::filesystem::path path = tuningsPath(device);
        fmt::print("tilings: tuned on this device for {} of {} layers ({}), the rules for the rest\n", tuned, layers,
                   path.empty() ? std::string("this run only: the cache folder is off") : path.string());
    } else {
        fmt::print("tilings: the ops' built-in rules{}\n",
                   o.untuned ? " (--untuned)" : "; `vkface bench --tune` measures this device's own");
    }
}

Result<void> benchNetwork(const GlobalOptions& global, const BenchOptions& o) {
    VKFACE_ASSIGN(Precision precision, parsePrecision(o.precision));
    graph::Graph g;
    std::string what;
    if (!o.model.empty()) {
        VKFACE_ASSIGN(g, loadOnnx(o.model));
        what = o.model;
    } else {
        VKFACE_ASSIGN(face::NetworkConfig config, face::configByName(o.config));
        VKFACE_ASSIGN(face::NetworkKind kind, face::kindByName(o.network));
        VKFACE_ASSIGN(g, face::buildNetwork(kind, config, o.seed));
        what = fmt::format("{} network, {} configuration", o.network, o.config);
    }
    std::unique_ptr<DeviceContext> device = openDevice(global);
    if (!device) {
        return makeError("no device");
    }
    VKFACE_ASSIGN(Roofline roofline, deviceRoofline(*device, o.remeasure));
    printHeader(*device, roofline);
    std::optional<Tunings> tunings = cachedTunings(*device, o);
    NetworkOptions options;
    options.precision = precision;
    options.name = "bench";
    options.tunings = tunings ? &*tunings : nullptr;
    VKFACE_ASSIGN(std::unique_ptr<Network> net, Network::create(*device, g, options));
    if (o.tune) {
        auto workload = [&](const Tunings& t) -> Result<TimeWorkload> {
            NetworkOptions rulesOptions = options, tunedOptions = options;
            rulesOptions.tunings = nullptr, tunedOptions.tunings = &t;
            VKFACE_ASSIGN(std::shared_ptr<Network> rules, Network::create(*device, g, rulesOptions));
            VKFACE_ASSIGN(std::shared_ptr<Network> tuned, Network::create(*device, g, tunedOptions));
            return TimeWorkload([&device, &roofline, rules, tuned](bool useTuned) {
                const Network& n = useTuned ? *tuned : *rules;
                return layerTimes(*device, roofline, [&](Recorder& r) { return n.record(r); });
            });
        };
        VKFACE_TRY(tuneLayers(*device, net->tunableLayers(), tunings, o, workload));
        options.tunings = &*tunings;
        net.reset();
        VKFACE_ASSIGN(net, Network::create(*device, g, options));
    }
    printTilings(net->tunedLayerCount(), net->tunableLayers().size(), *device, o);
    fmt::print("network: {} ({} weights), batch 1, {:.1f} M parameters, {:.3f} GFLOP per run\n", what, o.precision,
               net->graph().parameterCount() / 1e6, net->flops() / 1e9);

    std::map<std::string, HostTensor> inputs;
    for (std::size_t i = 0; i < net->inputCount(); ++i) {
        HostTensor t;
        t.dims = net->graph().inputs[i].dims;
        t.dims[0] = 1;
        t.values = randomValues(net->input(i).shape.elements(), o.seed + 100 + static_cast<std::uint32_t>(i));
        VKFACE_TRY(net->setInput(net->inputName(i), t.values));
        inputs[net->inputName(i)] = std::move(t);
    }
    VKFACE_TRY(net->run());
    std::vector<std::string> outputs;
    for (std::size_t i = 0; i < net->outputCount(); ++i) {
        outputs.push_back(net->outputName(i));
    }

    // Check first: the same ONNX model through OpenCV DNN (or the CPU reference).
    VKFACE_ASSIGN(Peer peer, Peer::create(net->graph()));
    VKFACE_ASSIGN(auto reference, peer.run(inputs, outputs));
    double worst = 0;
    for (const std::string& name : outputs) {
        VKFACE_ASSIGN(std::vector<float> ours, net->readOutput(name));
        worst = std::max(worst, scaledError(ours, reference.at(name).values));
    }
    fmt::print("outputs checked against {}: largest difference {:.2e} of the output's scale (tolerance "
               "{:.0e} for {} weights)\n",
               Peer::name(), worst, tolerance(precision), o.precision);
    if (!(worst <= tolerance(precision))) {
        return makeError(fmt::format("vkface's outputs differ from {}'s; not timing a wrong result", Peer::name()));
    }

    VKFACE_ASSIGN(ProfiledTiming t, profileCommands(*device, "bench", o.warmup, o.runs, roofline,
                                                    [&](Recorder& r) { return net->record(r); }));
    printTimings(t, o.warmup);
    const NetworkMemory m = net->memory();
    fmt::print("device memory: {} (weights {}, activations {}, inputs and outputs {})\n", formatBytes(m.total()),
               formatBytes(m.weights), formatBytes(m.activations), formatBytes(m.io));

    if (peer.opencv) {
        VKFACE_ASSIGN(Timing cv, timeRuns(o.warmup, o.runs, [&]() -> Result<void> {
                          VKFACE_TRY(peer.run(inputs, outputs));
                          return {};
                      }));
        fmt::print("OpenCV DNN {} (CPU, {} threads), same model and input: median {:.3f} ms; vkface / OpenCV = "
                   "{:.2f}x\n",
                   OpenCvNetwork::version(), OpenCvNetwork::threads(), cv.medianMs, t.plain.medianMs / cv.medianMs);
    } else {
        fmt::print("{}\n", kNoPeer);
    }
    if (!o.trace.empty()) {
        VKFACE_TRY(writeTrace(o.trace, t, device->describe()));
        fmt::print("trace: {}\n", o.trace);
    }
    return {};
}

Result<void> benchFrame(const GlobalOptions& global, const BenchOptions& o) {
    VKFACE_ASSIGN(Precision precision, parsePrecision(o.precision));
    VKFACE_ASSIGN(face::NetworkConfig config, face::configByName(o.config));
    VKFACE_ASSIGN(face::FaceNetworks networks, face::buildFaceNetworks(config, o.seed));
    std::unique_ptr<DeviceContext> device = openDevice(global);
    if (!device) {
        return makeError("no device");
    }
    VKFACE_ASSIGN(Roofline roofline, deviceRoofline(*device, o.remeasure));
    printHeader(*device, roofline);
    std::optional<Tunings> tunings = cachedTunings(*device, o);
    face::FaceModelOptions options;
    options.precision = precision;
    options.tunings = tunings ? &*tunings : nullptr;
    const auto& mouth = options.mouth.layout;
    const auto& eye = options.eye.layout;
    std::vector<std::uint8_t> mouthFrame(mouth.bytes()), eyeFrame(eye.bytes());
    std::mt19937 rng(o.seed);
    for (auto& b : mouthFrame) {
        b = static_cast<std::uint8_t>(rng());
    }
    for (auto& b : eyeFrame) {
        b = static_cast<std::uint8_t>(rng());
    }
    // A model with the tilings `t`, its rings filled with the frames (a steady state of recordFrame).
    auto makeModel = [&](const Tunings* t) -> Result<std::unique_ptr<face::FaceModel>> {
        face::FaceModelOptions modelOptions = options;
        modelOptions.tunings = t;
        VKFACE_ASSIGN(std::unique_ptr<face::FaceModel> m, face::FaceModel::create(*device, networks, modelOptions));
        VKFACE_TRY(m->setFrames(mouthFrame, eyeFrame));
        for (std::uint32_t i = 0; i <= config.frameOffset; ++i) {
            VKFACE_TRY(m->step());
        }
        return m;
    };
    const std::uint64_t frame = config.frameOffset + 1; // a steady-state phase of the rings
    VKFACE_ASSIGN(std::unique_ptr<face::FaceModel> model, makeModel(options.tunings));
    auto layersOf = [](const face::FaceModel& m) {
        std::vector<TunableLayer> layers;
        std::size_t tuned = 0;
        for (const Network* n : m.networks()) {
            std::vector<TunableLayer> l = n->tunableLayers();
            layers.insert(layers.end(), l.begin(), l.end());
            tuned += n->tunedLayerCount();
        }
        return std::pair{layers, tuned};
    };
    if (o.tune) {
        auto workload = [&](const Tunings& t) -> Result<TimeWorkload> {
            VKFACE_ASSIGN(std::shared_ptr<face::FaceModel> rules, makeModel(nullptr));
            VKFACE_ASSIGN(std::shared_ptr<face::FaceModel> tuned, makeModel(&t));
            return TimeWorkload([&device, &roofline, rules, tuned, frame](bool useTuned) {
                const face::FaceModel& m = useTuned ? *tuned : *rules;
                return layerTimes(*device, roofline, [&](Recorder& r) { return m.recordFrame(r, frame); });
            });
        };
        VKFACE_TRY(tuneLayers(*device, layersOf(*model).first, tunings, o, workload));
        model.reset();
        VKFACE_ASSIGN(model, makeModel(&*tunings));
    }
    const auto [frameLayers, frameTuned] = layersOf(*model);
    printTilings(frameTuned, frameLayers.size(), *device, o);
    fmt::print("frame: mouth {}x{} RGB + eye {}x{} gray -> preprocess, mouth, neutral and eye networks ({}, {} "
               "weights), gate -> 57 weights\n",
               mouth.width, mouth.height, eye.width, eye.height, o.config, o.precision);

    // Check: each network through OpenCV on the inputs the model read, gated on the CPU.
    struct Baseline {
        face::NetworkKind kind;
        const graph::Graph* graph;
        std::map<std::string, HostTensor> inputs;
        Peer peer;
    };
    std::vector<Baseline> baselines;
    for (auto [kind, g] : {std::pair{face::NetworkKind::MouthExpression, &networks.mouth},
                           std::pair{face::NetworkKind::Neutral, &networks.neutral},
                           std::pair{face::NetworkKind::EyeExpression, &networks.eye}}) {
        Baseline b{kind, g, {}, {}};
        VKFACE_ASSIGN(auto values, model->readNetworkInputs(kind));
        for (const graph::ValueInfo& in : g->inputs) {
            b.inputs[in.name] = {in.dims, values.at(in.name)};
        }
        VKFACE_ASSIGN(b.peer, Peer::create(*g));
        baselines.push_back(std::move(b));
    }
    std::vector<std::vector<float>> results;
    for (Baseline& b : baselines) {
        VKFACE_ASSIGN(auto out, b.peer.run(b.inputs, {face::networkOutput(b.kind)}));
        results.push_back(out.at(face::networkOutput(b.kind)).values);
    }
    std::vector<float> expected(57);
    const ops::GateControls gate = options.gate;
    const double g = 1.0 / (1.0 + std::exp(-gate.alpha * (results[1][0] + gate.beta)));
    // The face model delivers weights in the rig's range: the gate clamps the mouth's, a unit-range op the eye's.
    for (int i = 0; i < 50; ++i) {
        expected[i] = static_cast<float>(g * std::clamp(double(results[0][i]), 0.0, 1.0));
    }
    for (int i = 0; i < 7; ++i) {
        expected[50 + i] = std::clamp(results[2][i], 0.0f, 1.0f);
    }
    VKFACE_ASSIGN(std::vector<float> weights, model->readWeights());
    const double worst = scaledError(weights, expected);
    fmt::print("57 weights checked against {} (three networks, gated on the CPU): largest difference "
               "{:.2e} of the scale (tolerance {:.0e})\n",
               Peer::name(), worst, tolerance(precision));
    if (!(worst <= tolerance(precision))) {
        return makeError(fmt::format("vkface's weights differ from {}'s; not timing a wrong result", Peer::name()));
    }

    VKFACE_ASSIGN(ProfiledTiming t, profileCommands(*device, "bench frame", o.warmup, o.runs, roofline,
                                                    [&](Recorder& r) { return model->recordFrame(r, frame); }));
    printTimings(t, o.warmup);
    const face::FaceModelMemory m = model->memory();
    fmt::print("device memory: {} (weights {}, activations {}, network inputs and outputs {}, rings {}, frames {})\n",
               formatBytes(m.total()), formatBytes(m.networks.weights), formatBytes(m.networks.activations),
               formatBytes(m.networks.io), formatBytes(m.rings), formatBytes(m.frames));
    if (OpenCvNetwork::available()) {
        VKFACE_ASSIGN(Timing cv, timeRuns(o.warmup, o.runs, [&]() -> Result<void> {
                          for (Baseline& b : baselines) {
                              VKFACE_TRY(b.peer.run(b.inputs, {face::networkOutput(b.kind)}));
                          }
                          return {};
                      }));
        fmt::print("OpenCV DNN {} (CPU, {} threads), the three networks on the same inputs (no preprocessing): "
                   "median {:.3f} ms; vkface frame / OpenCV = {:.2f}x\n",
                   OpenCvNetwork::version(), OpenCvNetwork::threads(), cv.medianMs, t.plain.medianMs / cv.medianMs);
    } else {
        fmt::print("{}\n", kNoPeer);
    }
    if (!o.trace.empty()) {
        VKFACE_TRY(writeTrace(o.trace, t, device->describe()));
        fmt::print("trace: {}\n", o.trace);
    }
    return {};
}

void setupBench(CLI::App& cmd, GlobalOptions& global) {
    auto o = std::make_shared<BenchOptions>();
    cmd.description("Check, then time a network on the device: per-kernel table, roofline, latency, memory, and "
                    "OpenCV DNN on the same model and input");
    cmd.add_option("--model", o->model, "An ONNX model to run (default: a built network, see --config)");
    cmd.add_option("--config", o->config, "Built network configuration: paper (32 filters) or small")
        ->capture_default_str();
    cmd.add_option("--network", o->network, "Built network: mouth, neutral or eye")->capture_default_str();
    cmd.add_option("--precision", o->precision,
                   "Weight storage: fp32, fp16 or int8 (int8 for fully connected layers, with fp16 convolutions)")
        ->capture_default_str();
    cmd.add_option("--runs", o->runs, "Timed runs (medians are reported)")
        ->capture_default_str()
        ->check(countIn(1, 100000));
    cmd.add_option("--warmup", o->warmup, "Untimed runs first")->capture_default_str()->check(countIn(0, 100000));
    cmd.add_option("--trace", o->trace, "Write a Chrome trace-event JSON file (opens in Perfetto)");
    cmd.add_option("--seed", o->seed, "Seed of the random weights and inputs")->capture_default_str();
    cmd.add_flag("--all-networks", o->allNetworks, "Run a whole frame: mouth, neutral and eye networks and the gate");
    cmd.add_flag("--remeasure-roofline", o->remeasure, "Measure the device's roofline again instead of the cache");
    cmd.add_flag("--tune", o->tune,
                 "First tune each layer's tiling on this device (minutes on a CPU driver) and cache it; later runs "
                 "use the cache");
    cmd.add_flag("--untuned", o->untuned, "Use the ops' built-in tilings, not the device's tuned ones")
        ->excludes("--tune");
    cmd.add_option("--tune-runs", o->tuneRuns, "Timed runs per candidate tiling when tuning")
        ->capture_default_str()
        ->check(countIn(1, 1000));
    cmd.callback([o, &global] {
        o->verbose = global.verbose;
        Result<void> r = o->allNetworks ? benchFrame(global, *o) : benchNetwork(global, *o);
        if (!r && exitCode() == 0) {
            fail(r.error().message);
        }
    });
}

} // namespace

VKFACE_COMMAND(bench, setupBench);

} // namespace vkface::tools
