#include "engine/tuning.hpp"

#include "core/files.hpp"
#include "engine/profiler.hpp"
#include "kernels/shaders.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <set>

// The tilings in the cache file, under their members' names (a missing one is an error that names it).
namespace vkface::ops {
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(Conv2dTiling, outputsPerRow, channelVec4s, workgroupSize, texelWeights, texelInput,
                                   unrollRows)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(FullyConnectedTiling, kSteps, words, batchTile, subgroupReduce, texelWeights,
                                   texelInput, workgroupSize, fusedSum, unrollSteps, vec4Input)
} // namespace vkface::ops

namespace vkface {

namespace {

constexpr int kFormat = 1;
// Outputs of a candidate tiling agree with the rule's to this fraction of the output's scale: the same weights
// in the same storage, summed in another order.
constexpr double kTolerance = 1e-3;
// Rounds of the rule and the best candidate timed in turns before the best is kept, and how many of them the
// best must win (with no real difference, 4 or 5 wins of 5 come one time in 5; with the margin on the medians
// as well, a winner of a noisy minute seldom stays).
constexpr std::uint32_t kConfirmRounds = 5;
constexpr std::uint32_t kConfirmWins = 4;

std::uint32_t ceilDiv(std::uint64_t a, std::uint64_t b) {
    return static_cast<std::uint32_t>((a + b - 1) / b);
}

std::vector<float> randomValues(std::size_t n, float scale, std::mt19937& rng) {
    std::uniform_real_distribution<float> dist(-scale, scale);
    std::vector<float> v(n);
    for (float& x : v) {
        x = dist(rng);
    }
    return v;
}

// The median over `runs` runs of the sum of the recording's dispatches and barriers, in microseconds, after a
// run checked by `check`.
Result<double> timeRecording(DeviceContext& device, std::uint32_t runs, const std::function<void(Recorder&)>& record,
                             const std::function<Result<void>()>& check) {
    VKFACE_ASSIGN(std::vector<double> ns, profileRecordings(device, runs, record, check, "a layer being tuned"));
    return median(ns) / 1000.0;
}

double scaledDifference(const std::vector<float>& a, const std::vector<float>& b) {
    double scale = 0, worst = 0;
    for (std::size_t i = 0; i < b.size(); ++i) {
        scale = std::max(scale, std::abs(double(b[i])));
    }
    for (std::size_t i = 0; i < b.size(); ++i) {
        const double d = std::abs(double(a[i]) - double(b[i]));
        worst = std::max(worst, std::isfinite(d) ? d : INFINITY);
    }
    return worst / std::max(scale, 1e-30);
}

// One layer's data and runs: the op built with a tiling, fed the same weights and input every time.
class LayerBench {
public:
    static Result<LayerBench> create(DeviceContext& device, const TunableLayer& layer, std::uint32_t seed) {
        LayerBench b;
        b.device_ = &device;
        b.layer_ = layer;
        std::mt19937 rng(seed);
        Shape in, out;
        if (const auto* c = std::get_if<ops::Conv2dConfig>(&layer.config)) {
            if (layer.instances == 0 || layer.instances > ops::kConv2dMaxInstances || layer.batch == 0) {
                return makeError(fmt::format("'{}': a convolution is tuned for 1 to {} instances and a positive batch",
                                             layer.name, ops::kConv2dMaxInstances));
            }
            VKFACE_TRY(ops::validate(*c));
            const std::size_t taps = std::size_t(c->inChannels) * c->kernelH * c->kernelW;
            b.weights_ = randomValues(taps * c->outChannels * c->weightSets, 1.0f / std::sqrt(float(taps)), rng);
            b.bias_ = randomValues(std::size_t(c->outChannels) * c->weightSets, 0.1f, rng);
            in = c->inputShape(layer.batch * layer.instances);
            out = c->outputShape(layer.batch * layer.instances);
        } else {
            const auto& f = std::get<ops::FullyConnectedConfig>(layer.config);
            if (f.inFeatures == 0 || f.outFeatures == 0 || f.maxBatch == 0) {
                return makeError(
                    fmt::format("'{}': a fully connected layer needs positive features and batch", layer.name));
            }
            b.weights_ =
                randomValues(std::size_t(f.inFeatures) * f.outFeatures, 1.0f / std::sqrt(float(f.inFeatures)), rng);
            b.bias_ = randomValues(f.outFeatures, 0.1f, rng);
            in = {f.maxBatch, f.inFeatures, 1, 1};
            out = {f.maxBatch, f.outFeatures, 1, 1};
        }
        VKFACE_ASSIGN(b.input_, Tensor::create(device, {in}, fmt::format("{} tuning input", layer.name)));
        VKFACE_ASSIGN(b.output_, Tensor::create(device, {out}, fmt::format("{} tuning output", layer.name)));
        std::uniform_real_distribution<float> unit(0.0f, 1.0f);
        std::vector<float> x(in.elements());
        for (float& v : x) {
            v = unit(rng);
        }
        VKFACE_TRY(b.input_.upload(x));
        return b;
    }

    // The layer's median time with `tiling`, its output compared with `reference` (or, when empty, kept there).
    // With `seen`, a tiling the op makes the same as one in it (create() drops what the shapes or the device
    // cannot use) is not timed again: none is returned.
    template <typename Tiling>
    Result<std::optional<double>> time(const Tiling& tiling, std::uint32_t runs, std::vector<float>& reference,
                                       std::set<std::string>* seen = nullptr) {
        const std::vector<float> poison(output_.view().shape.elements(), NAN);
        VKFACE_TRY(output_.upload(poison));
        auto check = [&]() -> Result<void> {
            VKFACE_ASSIGN(std::vector<float> values, output_.download());
            if (reference.empty()) {
                reference = std::move(values);
                return {};
            }
            const double d = scaledDifference(values, reference);
            if (!(d <= kTolerance)) {
                return makeError(fmt::format("'{}' with tiling {} computes outputs {:.2e} of their scale away from the "
                                             "rule's tiling (tolerance {:.0e}): a kernel bug for that tiling",
                                             layer_.name, describe(tiling), d, kTolerance));
            }
            return {};
        };
        if constexpr (std::is_same_v<Tiling, ops::Conv2dTiling>) {
            const auto& c = std::get<ops::Conv2dConfig>(layer_.config);
            VKFACE_ASSIGN(ops::Conv2d op, ops::Conv2d::create(*device_, c, tiling, layer_.name));
            VKFACE_ASSIGN(bool fresh, prepare(op, seen));
            if (!fresh) {
                return std::optional<double>();
            }
            std::vector<ops::Conv2d::Instance> instances;
            for (std::uint32_t i = 0; i < layer_.instances; ++i) {
                instances.push_back({input_.view().items(i * layer_.batch, layer_.batch),
                                     output_.view().items(i * layer_.batch, layer_.batch), i % c.weightSets});
            }
            VKFACE_ASSIGN(double us, timeRecording(
                                         *device_, runs, [&](Recorder& r) { op.record(r, instances); }, check));
            return std::optional<double>(us);
        } else {
            const auto& f = std::get<ops::FullyConnectedConfig>(layer_.config);
            VKFACE_ASSIGN(ops::FullyConnected op, ops::FullyConnected::create(*device_, f, tiling, layer_.name));
            VKFACE_ASSIGN(bool fresh, prepare(op, seen));
            if (!fresh) {
                return std::optional<double>();
            }
            VKFACE_ASSIGN(double us, timeRecording(
                                         *device_, runs,
                                         [&](Recorder& r) { op.record(r, input_.view(), output_.view()); }, check));
            return std::optional<double>(us);
        }
    }

    // The last tiling timed as the op made it (with what its shapes or the device cannot use dropped).
    const std::string& lastEffective() const { return lastEffective_; }

private:
    // Notes the tiling as the op made it; false where `seen` has it already, else the weights are uploaded.
    template <typename Op>
    Result<bool> prepare(Op& op, std::set<std::string>* seen) {
        lastEffective_ = describe(op.tiling());
        if (seen && !seen->insert(lastEffective_).second) {
            return false;
        }
        VKFACE_TRY(op.upload(weights_, bias_));
        return true;
    }

    DeviceContext* device_ = nullptr;
    TunableLayer layer_;
    std::string lastEffective_;
    std::vector<float> weights_, bias_;
    Tensor input_, output_;
};

// One parameter of a tiling and the values worth trying for it on this layer.
template <typename Tiling>
struct Axis {
    std::function<void(Tiling&, std::uint32_t)> set;
    std::vector<std::uint32_t> values;
};

std::vector<Axis<ops::Conv2dTiling>> convAxes(const ops::Conv2dConfig& c, const DeviceContext& device) {
    std::vector<std::uint32_t> columns;
    const std::uint32_t width = c.usedWidth();
    for (std::uint32_t blocks = 1; blocks <= width; ++blocks) { // down to one column an invocation (GPUs)
        const std::uint32_t v = ceilDiv(ceilDiv(width, blocks), c.poolW) * c.poolW;
        if (v <= 32 && std::find(columns.begin(), columns.end(), v) == columns.end()) {
            columns.push_back(v);
        }
    }
    std::vector<std::uint32_t> channels;
    for (std::uint32_t v : {1u, 2u, 4u, 8u}) {
        if (v <= ceilDiv(c.outChannels, 4)) {
            channels.push_back(v);
        }
    }
    std::vector<std::uint32_t> workgroups{0};
    for (std::uint32_t v : {16u, 32u, 64u, 128u, 256u}) {
        if (v <= device.limits().maxComputeWorkGroupInvocations) {
            workgroups.push_back(v);
        }
    }
    return {
        {[](ops::Conv2dTiling& t, std::uint32_t v) { t.outputsPerRow = v; }, columns},
        {[](ops::Conv2dTiling& t, std::uint32_t v) { t.channelVec4s = v; }, channels},
        {[](ops::Conv2dTiling& t, std::uint32_t v) { t.unrollRows = v != 0; }, {0, 1}},
        {[](ops::Conv2dTiling& t, std::uint32_t v) { t.workgroupSize = v; }, workgroups},
        {[](ops::Conv2dTiling& t, std::uint32_t v) { t.texelWeights = v != 0; }, {0, 1}},
        {[](ops::Conv2dTiling& t, std::uint32_t v) { t.texelInput = v != 0; }, {0, 1}},
    };
}

std::vector<Axis<ops::FullyConnectedTiling>> fcAxes(const ops::FullyConnectedConfig& c, const DeviceContext& device) {
    const std::uint32_t subgroup = std::max<std::uint32_t>(device.limits().subgroupSize, 1);
    std::vector<std::uint32_t> steps{8, 16, 32, 64, 128};
    if (const std::uint32_t one = ceilDiv(c.inFeatures, subgroup);
        one <= 256 && std::find(steps.begin(), steps.end(), one) == steps.end()) {
        steps.push_back(one); // one subgroup covers the input features
    }
    std::vector<std::uint32_t> workgroups;
    for (std::uint32_t v : {subgroup, 32u, 64u, 128u, 256u}) {
        if (v % subgroup == 0 && v <= device.limits().maxComputeWorkGroupInvocations &&
            std::find(workgroups.begin(), workgroups.end(), v) == workgroups.end()) {
            workgroups.push_back(v);
        }
    }
    std::vector<std::uint32_t> tiles{1};
    for (std::uint32_t v : {2u, 4u}) {
        if (v <= c.maxBatch) {
            tiles.push_back(v);
        }
    }
    return {
        {[](ops::FullyConnectedTiling& t, std::uint32_t v) { t.kSteps = v; }, steps},
        // The rule's form for layers of many inputs, as one move: one parameter at a time never reaches it from
        // a looped rule whose features a lane are not a multiple of 4 (the 1000-input layers: quads need one,
        // and unrolled or longer alone each lose).
        {[](ops::FullyConnectedTiling& t, std::uint32_t v) { t.kSteps = v, t.unrollSteps = true, t.vec4Input = true; },
         {64, 128}},
        {[](ops::FullyConnectedTiling& t, std::uint32_t v) { t.words = v; }, {1, 2, 4}},
        {[](ops::FullyConnectedTiling& t, std::uint32_t v) { t.unrollSteps = v != 0; }, {0, 1}},
        {[](ops::FullyConnectedTiling& t, std::uint32_t v) { t.vec4Input = v != 0; }, {0, 1}},
        {[](ops::FullyConnectedTiling& t, std::uint32_t v) { t.workgroupSize = v; }, workgroups},
        {[](ops::FullyConnectedTiling& t, std::uint32_t v) { t.batchTile = v; }, tiles},
        {[](ops::FullyConnectedTiling& t, std::uint32_t v) { t.fusedSum = v != 0; }, {0, 1}},
        {[](ops::FullyConnectedTiling& t, std::uint32_t v) { t.subgroupReduce = v != 0; }, {0, 1}},
        {[](ops::FullyConnectedTiling& t, std::uint32_t v) { t.texelWeights = v != 0; }, {0, 1}},
        {[](ops::FullyConnectedTiling& t, std::uint32_t v) { t.texelInput = v != 0; }, {0, 1}},
    };
}

// Tilings worth building: ones the op can take (create() aborts on the others rather than failing) within the
// register and compile-time budget of a kernel (straight-line code of a few hundred multiply-add blocks; more
// spills on every device and takes seconds to compile on CPU drivers).
bool worthTrying(const ops::Conv2dTiling& t, const ops::Conv2dConfig& c, const DeviceContext& device) {
    return t.outputsPerRow > 0 && t.channelVec4s > 0 && t.outputsPerRow % c.poolW == 0 &&
           t.workgroupSize <= device.limits().maxComputeWorkGroupInvocations &&
           t.outputsPerRow * t.channelVec4s * 4 <= 256;
}

bool worthTrying(const ops::FullyConnectedTiling& t, const ops::FullyConnectedConfig&, const DeviceContext& device) {
    return t.kSteps > 0 && t.words > 0 && t.batchTile > 0 &&
           t.workgroupSize <= device.limits().maxComputeWorkGroupInvocations && t.words * t.batchTile <= 8 &&
           (!t.unrollSteps || t.kSteps * t.words * t.batchTile <= 512);
}

template <typename Tiling, typename Config>
Result<LayerTuning> search(DeviceContext& device, LayerBench& bench, const TunableLayer& layer, const Config& config,
                           const Tiling& rule, const std::vector<Axis<Tiling>>& axes, const TuningOptions& options) {
    LayerTuning result;
    result.name = layer.name;
    result.key = tuningKey(layer);
    std::vector<float> reference;
    std::set<std::string> tried{describe(rule)}, effective; // as asked for, and as the op made them
    VKFACE_ASSIGN(std::optional<double> ruleTime, bench.time(rule, options.runs, reference, &effective));
    double ruleUs = ruleTime.value();
    result.ruleTiling = bench.lastEffective();
    std::string bestEffective = result.ruleTiling;
    ++result.candidates;
    if (options.progress) {
        options.progress(fmt::format("{}: rule {} {:.1f} us", layer.name, result.ruleTiling, ruleUs));
    }
    Tiling best = rule;
    double bestUs = ruleUs;
    for (std::uint32_t pass = 0; pass < options.passes; ++pass) {
        bool improved = false;
        for (const Axis<Tiling>& axis : axes) {
            const Tiling base = best; // every value of this axis against the best of the axes before it
            for (std::uint32_t value : axis.values) {
                Tiling candidate = base;
                axis.set(candidate, value);
                if (!worthTrying(candidate, config, device) || !tried.insert(describe(candidate)).second) {
                    continue;
                }
                Result<std::optional<double>> us = bench.time(candidate, options.runs, reference, &effective);
                if (us && !us->has_value()) {
                    continue; // the same as a tiling timed already, once the op made it
                }
                ++result.candidates;
                if (!us) {
                    ++result.rejected;
                    if (options.progress) {
                        options.progress(
                            fmt::format("{}: {} not used: {}", layer.name, describe(candidate), us.error().message));
                    }
                    continue;
                }
                if (options.progress) {
                    options.progress(fmt::format("{}: {} {:.1f} us", layer.name, bench.lastEffective(), **us));
                }
                if (**us < bestUs * (1.0 - options.minGain)) {
                    best = candidate, bestUs = **us, bestEffective = bench.lastEffective(), improved = true;
                }
            }
        }
        if (!improved) {
            break;
        }
    }
    // A winner of a noisy minute is not kept: the best and the rule are timed again in turns, and the best stays
    // only where it still wins by the margin.
    if (bestEffective != result.ruleTiling) {
        std::vector<double> bestRounds, ruleRounds;
        std::uint32_t wins = 0;
        for (std::uint32_t round = 0; round < kConfirmRounds; ++round) {
            VKFACE_ASSIGN(std::optional<double> r, bench.time(rule, options.runs, reference));
            VKFACE_ASSIGN(std::optional<double> b, bench.time(best, options.runs, reference));
            ruleRounds.push_back(r.value()), bestRounds.push_back(b.value());
            wins += b.value() < r.value();
        }
        ruleUs = median(ruleRounds), bestUs = median(bestRounds);
        const bool kept = wins >= kConfirmWins && bestUs < ruleUs * (1.0 - options.minGain);
        if (options.progress) {
            options.progress(fmt::format("{}: {} {:.1f} us against the rule's {:.1f} in {} alternated rounds, {} won{}",
                                         layer.name, bestEffective, bestUs, ruleUs, kConfirmRounds, wins,
                                         kept ? "" : ": the rule stays"));
        }
        if (!kept) {
            best = rule, bestUs = ruleUs, bestEffective = result.ruleTiling;
        }
    }
    result.entry = {best, bestUs, ruleUs};
    result.rule = rule;
    result.tunedTiling = bestEffective;
    return result;
}

} // namespace

std::string tuningKey(const TunableLayer& layer) {
    if (const auto* c = std::get_if<ops::Conv2dConfig>(&layer.config)) {
        return fmt::format("conv2d {}x{}x{} -> {} kernel {}x{} stride {}x{} pad {},{},{},{} dilation {}x{} relu {} "
                           "pool {}x{} sets {} {} instances {} batch {}",
                           c->inChannels, c->inHeight, c->inWidth, c->outChannels, c->kernelH, c->kernelW, c->strideH,
                           c->strideW, c->padTop, c->padLeft, c->padBottom, c->padRight, c->dilationH, c->dilationW,
                           c->relu ? 1 : 0, c->poolH, c->poolW, c->weightSets, precisionInfo(c->precision).name,
                           layer.instances, layer.batch);
    }
    const auto& f = std::get<ops::FullyConnectedConfig>(layer.config);
    return fmt::format("fully_connected {} -> {} relu {} {} batch {} chunk {}", f.inFeatures, f.outFeatures,
                       f.relu ? 1 : 0, precisionInfo(f.precision).name, f.maxBatch, f.maxChunkBytes);
}

std::optional<ops::Conv2dTiling> Tunings::conv2d(const ops::Conv2dConfig& config, std::uint32_t instances,
                                                 std::uint32_t batch) const {
    auto it = entries.find(tuningKey({"", config, instances, batch}));
    if (it == entries.end() || !std::holds_alternative<ops::Conv2dTiling>(it->second.tiling)) {
        return std::nullopt;
    }
    return std::get<ops::Conv2dTiling>(it->second.tiling);
}

std::optional<ops::FullyConnectedTiling> Tunings::fullyConnected(const ops::FullyConnectedConfig& config) const {
    auto it = entries.find(tuningKey({"", config, 1, config.maxBatch}));
    if (it == entries.end() || !std::holds_alternative<ops::FullyConnectedTiling>(it->second.tiling)) {
        return std::nullopt;
    }
    return std::get<ops::FullyConnectedTiling>(it->second.tiling);
}

std::string tunedKernelsVersion() {
    std::uint64_t hash = 1469598103934665603ull; // FNV-1a over the SPIR-V words of the tunable kernels
    for (std::string_view name : kernels::shaderNames()) {
        if (!name.starts_with("conv2d") && !name.starts_with("fully_connected")) {
            continue;
        }
        for (char ch : name) {
            hash = (hash ^ std::uint8_t(ch)) * 1099511628211ull;
        }
        for (std::uint32_t word : kernels::findShader(name)) {
            hash = (hash ^ word) * 1099511628211ull;
        }
    }
    return fmt::format("{:016x}", hash);
}

std::filesystem::path tuningsPath(const DeviceContext& device) {
    if (device.cacheDir() == "none" || device.cacheDir().empty()) {
        return {};
    }
    return device.cacheDir() / ("tunings-" + device.cacheKey() + ".json");
}

Result<std::optional<Tunings>> loadTunings(const DeviceContext& device) {
    const std::filesystem::path path = tuningsPath(device);
    if (path.empty()) {
        return std::optional<Tunings>();
    }
    return loadTunings(device, path);
}

Result<std::optional<Tunings>> loadTunings(const DeviceContext& device, const std::filesystem::path& path) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) {
        return std::optional<Tunings>();
    }
    std::ifstream in(path);
    if (!in) {
        return makeError(fmt::format("cannot read the tuned tilings {}: check its permissions, or delete it to use "
                                     "the built-in rules",
                                     path.string()));
    }
    try {
        const nlohmann::json j = nlohmann::json::parse(in);
        if (j.at("format").get<int>() != kFormat || j.at("device_key").get<std::string>() != device.cacheKey() ||
            j.at("kernels").get<std::string>() != tunedKernelsVersion()) {
            return std::optional<Tunings>(); // another format, device or build of the kernels: not used
        }
        Tunings t;
        for (const nlohmann::json& e : j.at("layers")) {
            TunedEntry entry;
            const std::string op = e.at("op").get<std::string>();
            if (op == "conv2d") {
                entry.tiling = e.at("tiling").get<ops::Conv2dTiling>();
            } else if (op == "fully_connected") {
                entry.tiling = e.at("tiling").get<ops::FullyConnectedTiling>();
            } else {
                throw nlohmann::json::other_error::create(501, "unknown op '" + op + "'", &e);
            }
            entry.microseconds = e.at("us").get<double>();
            entry.ruleMicroseconds = e.at("rule_us").get<double>();
            t.entries[e.at("key").get<std::string>()] = entry;
        }
        return std::optional<Tunings>(std::move(t));
    } catch (const nlohmann::json::exception& e) {
        return makeError(fmt::format("the tuned tilings {} are damaged ({}): run `vkface bench --tune` to measure them "
                                     "again, or delete the file to use the built-in rules",
                                     path.string(), e.what()));
    }
}

Result<void> saveTunings(const DeviceContext& device, const Tunings& tunings, const std::filesystem::path& path) {
    nlohmann::json layers = nlohmann::json::array();
    for (const auto& [key, entry] : tunings.entries) {
        const bool conv = std::holds_alternative<ops::Conv2dTiling>(entry.tiling);
        layers.push_back({{"key", key},
                          {"op", conv ? "conv2d" : "fully_connected"},
                          {"tiling", conv ? nlohmann::json(std::get<ops::Conv2dTiling>(entry.tiling))
                                          : nlohmann::json(std::get<ops::FullyConnectedTiling>(entry.tiling))},
                          {"us", entry.microseconds},
                          {"rule_us", entry.ruleMicroseconds}});
    }
    const nlohmann::json j{{"format", kFormat},
                           {"device", device.describe()},
                           {"device_key", device.cacheKey()},
                           {"kernels", tunedKernelsVersion()},
                           {"layers", layers}};
    std::error_code ec;
    std::filesystem::create_directories(path.parent_path(), ec);
    if (Result<void> written = replaceFile(path, j.dump(2) + "\n"); !written) {
        return std::move(written).error().context(
            fmt::format("saving the tuned tilings to {} (the previous file, if any, is unchanged)", path.string()));
    }
    return {};
}

Result<LayerTuning> tuneLayer(DeviceContext& device, const TunableLayer& layer, const TuningOptions& options) {
    if (options.runs == 0) {
        return makeError("tuning needs at least one timed run per candidate");
    }
    VKFACE_ASSIGN(LayerBench bench, LayerBench::create(device, layer, options.seed));
    if (const auto* c = std::get_if<ops::Conv2dConfig>(&layer.config)) {
        return search(device, bench, layer, *c, ops::conv2dTiling(*c, device), convAxes(*c, device), options);
    }
    const auto& f = std::get<ops::FullyConnectedConfig>(layer.config);
    return search(device, bench, layer, f, ops::fullyConnectedTiling(f, device), fcAxes(f, device), options);
}

Result<std::vector<InPlaceCheck>> confirmInPlace(std::vector<LayerTuning>& results,
                                                 const std::vector<TunableLayer>& layers, const TimeWorkload& time,
                                                 const TuningOptions& options) {
    std::vector<LayerTuning*> checked;
    for (LayerTuning& r : results) {
        if (r.tunedTiling != r.ruleTiling) {
            checked.push_back(&r);
        }
    }
    std::vector<InPlaceCheck> checks(checked.size());
    if (checked.empty()) {
        return checks;
    }
    std::vector<std::string> keys;
    for (const TunableLayer& layer : layers) {
        keys.push_back(tuningKey(layer));
    }
    // The rows of every layer with the key, summed.
    auto timeOf = [&](const LayerTimes& rows, const std::string& key) {
        double sum = 0;
        for (std::size_t l = 0; l < layers.size(); ++l) {
            if (keys[l] != key) {
                continue;
            }
            for (const auto& [label, us] : rows) {
                if (label == layers[l].name || label.starts_with(layers[l].name + " (")) {
                    sum += us;
                }
            }
        }
        return sum;
    };
    std::vector<std::vector<double>> ruleRounds(checked.size()), tunedRounds(checked.size());
    for (std::uint32_t round = 0; round < kConfirmRounds; ++round) {
        VKFACE_ASSIGN(LayerTimes rules, time(false));
        VKFACE_ASSIGN(LayerTimes tuned, time(true));
        for (std::size_t i = 0; i < checked.size(); ++i) {
            const double r = timeOf(rules, checked[i]->key), t = timeOf(tuned, checked[i]->key);
            if (r <= 0 || t <= 0) {
                return makeError(fmt::format("'{}' has no timed rows in the workload: its dispatches are not named "
                                             "after it",
                                             checked[i]->name));
            }
            ruleRounds[i].push_back(r), tunedRounds[i].push_back(t);
            checks[i].wins += t < r;
        }
    }
    for (std::size_t i = 0; i < checked.size(); ++i) {
        InPlaceCheck& c = checks[i];
        c.name = checked[i]->name;
        const auto sharing = std::count(keys.begin(), keys.end(), checked[i]->key);
        if (sharing > 1) {
            c.name += fmt::format(" (+{} of the same shapes)", sharing - 1);
        }
        c.rounds = kConfirmRounds;
        c.ruleUs = median(ruleRounds[i]), c.tunedUs = median(tunedRounds[i]);
        c.kept = c.wins >= kConfirmWins && c.tunedUs < c.ruleUs * (1.0 - options.minGain);
        if (options.progress) {
            options.progress(fmt::format("{}: in place {} {:.1f} us against the rule's {:.1f}, {} of {} rounds won{}",
                                         c.name, checked[i]->tunedTiling, c.tunedUs, c.ruleUs, c.wins, c.rounds,
                                         c.kept ? "" : ": the rule stays"));
        }
        LayerTuning& r = *checked[i];
        if (c.kept) {
            r.entry.microseconds = c.tunedUs, r.entry.ruleMicroseconds = c.ruleUs;
        } else {
            r.entry = {r.rule, c.ruleUs, c.ruleUs};
            r.tunedTiling = r.ruleTiling;
        }
    }
    return checks;
}

std::string describe(const ops::Conv2dTiling& t) {
    return fmt::format("{}x{}{}{}{}{}", t.outputsPerRow, t.channelVec4s * 4, t.unrollRows ? " unrolled" : "",
                       t.workgroupSize ? fmt::format(" wg{}", t.workgroupSize) : "",
                       t.texelWeights ? "" : " buffer-weights", t.texelInput ? "" : " buffer-input");
}

std::string describe(const ops::FullyConnectedTiling& t) {
    return fmt::format("k{} w{}{}{}{}{}{}{}{}{}", t.kSteps, t.words,
                       t.batchTile > 1 ? fmt::format(" b{}", t.batchTile) : "", t.unrollSteps ? " unrolled" : "",
                       t.vec4Input ? " quads" : "", t.workgroupSize ? fmt::format(" wg{}", t.workgroupSize) : "",
                       t.fusedSum ? "" : " two-pass", t.subgroupReduce ? "" : " no-subgroup",
                       t.texelWeights ? "" : " buffer-weights", t.texelInput ? "" : " buffer-input");
}

} // namespace vkface
