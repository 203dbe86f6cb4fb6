#include "face/networks.hpp"

#include "rig/rig.hpp"

#include <cmath>
#include <cstdio>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <random>

namespace vkface::face {

namespace {

using graph::Attribute;
using Ints = std::vector<std::int64_t>;

class Weights {
public:
    explicit Weights(std::uint32_t seed)
        : rng_(seed) {}

    // He-uniform for weights feeding a ReLU, U(-1/sqrt(fanIn), 1/sqrt(fanIn)) for biases (PyTorch's default).
    graph::TensorData weight(Ints dims, std::uint64_t fanIn) {
        return uniform(std::move(dims), std::sqrt(6.0 / fanIn));
    }
    graph::TensorData bias(std::int64_t n, std::uint64_t fanIn) { return uniform({n}, 1.0 / std::sqrt(double(fanIn))); }

private:
    graph::TensorData uniform(Ints dims, double bound) {
        graph::TensorData t;
        t.dims = std::move(dims);
        std::uniform_real_distribution<float> dist(static_cast<float>(-bound), static_cast<float>(bound));
        t.values.resize(t.elements());
        for (float& v : t.values) {
            v = dist(rng_);
        }
        return t;
    }
    std::mt19937 rng_;
};

// The scalar -1 that turns rest.* into its negation for the difference's Add.
const char* const kRestNegate = "rest.negate";

std::uint32_t convOut(std::uint32_t in, std::uint32_t kernel) {
    return in >= kernel ? in - kernel + 1 : 0;
}

// Elements of one tower's flattened output: conv1 -> pool, then conv2 and conv3 where the tower has them.
std::uint64_t towerFeaturesCount(const NetworkConfig& c, bool large) {
    std::uint32_t w = large ? c.largeWidth : c.smallWidth, h = large ? c.largeHeight : c.smallHeight;
    w = convOut(w, c.kernel) / c.pool;
    h = convOut(h, c.kernel) / c.pool;
    for (std::uint32_t layer = 2; layer <= c.convLayers; ++layer) {
        w = convOut(w, c.kernel);
        h = convOut(h, c.kernel);
    }
    return std::uint64_t(c.convLayers == 1 ? c.conv1Filters : c.conv2Filters) * w * h;
}

Result<void> check(const NetworkConfig& c) {
    if (c.conv1Filters == 0 || c.conv2Filters == 0 || c.hidden == 0 || c.kernel == 0 || c.pool == 0 ||
        c.frameOffset == 0 || c.frameOffset > 64) {
        return makeError("a network configuration needs positive filter counts, hidden size, kernel and pool, and a "
                         "frame offset k from 1 to 64");
    }
    if (c.convLayers < 1 || c.convLayers > 3) {
        return makeError(fmt::format("a tower has 1, 2 or 3 convolutions, not {}", c.convLayers));
    }
    for (bool large : {false, true}) {
        if (towerFeaturesCount(c, large) == 0) {
            // conv1 -> pool must leave 1 + (layers - 1)(kernel - 1) samples for the later convolutions.
            const std::uint32_t least = c.pool * (1 + (c.convLayers - 1) * (c.kernel - 1)) + c.kernel - 1;
            return makeError(fmt::format(
                "a tower of {} convolutions of {}x{} with {}x{} pooling leaves nothing of a {}x{} input (the {} "
                "one); each side needs at least {} (vkface train --inputs)",
                c.convLayers, c.kernel, c.kernel, c.pool, c.pool, large ? c.largeWidth : c.smallWidth,
                large ? c.largeHeight : c.smallHeight, large ? "large" : "small", least));
        }
    }
    return {};
}

} // namespace

NetworkConfig paperConfig() {
    return NetworkConfig{};
}

NetworkConfig smallConfig() {
    NetworkConfig c;
    c.preset = "small";
    c.conv1Filters = 4;
    c.conv2Filters = 6;
    c.hidden = 48;
    return c;
}

NetworkConfig shippedConfig() {
    NetworkConfig c;
    c.preset = "shipped";
    c.conv1Filters = 16;
    c.conv2Filters = 16;
    c.kernel = 5;
    c.hidden = 192;
    c.largeWidth = 40;
    c.largeHeight = 35;
    c.smallWidth = 20;
    c.smallHeight = 18;
    return c;
}

Result<NetworkConfig> configByName(std::string_view name) {
    if (name == "paper") {
        return paperConfig();
    }
    if (name == "small") {
        return smallConfig();
    }
    if (name == "shipped") {
        return shippedConfig();
    }
    return makeError(fmt::format("unknown network configuration '{}'; use paper, small or shipped", name));
}

Result<void> setInputSizes(NetworkConfig& config, std::string_view text) {
    unsigned lw = 0, lh = 0, sw = 0, sh = 0;
    char end = 0;
    const std::string copy(text);
    if (std::sscanf(copy.c_str(), "%ux%u,%ux%u%c", &lw, &lh, &sw, &sh, &end) != 4) {
        return makeError(fmt::format("input sizes '{}' are not LARGExLARGE,SMALLxSMALL, e.g. 40x35,20x18", text));
    }
    for (unsigned side : {lw, lh, sw, sh}) {
        if (side < 4 || side > 512) {
            return makeError(fmt::format("input sizes '{}': each side is 4 to 512 samples", text));
        }
    }
    NetworkConfig c = config;
    c.largeWidth = lw;
    c.largeHeight = lh;
    c.smallWidth = sw;
    c.smallHeight = sh;
    VKFACE_TRY(check(c));
    config = c;
    return {};
}

std::string toJson(const NetworkConfig& c) {
    nlohmann::json j = {{"preset", c.preset},
                        {"conv1_filters", c.conv1Filters},
                        {"conv2_filters", c.conv2Filters},
                        {"kernel", c.kernel},
                        {"pool", c.pool},
                        {"hidden", c.hidden},
                        {"frame_offset", c.frameOffset},
                        {"large", {c.largeWidth, c.largeHeight}},
                        {"small", {c.smallWidth, c.smallHeight}},
                        {"shared_towers", c.sharedTowers},
                        {"conv_layers", c.convLayers},
                        {"temporal", c.temporal},
                        {"rest", c.rest}};
    return j.dump();
}

Result<NetworkConfig> configFromJson(const std::string& text) {
    try {
        const nlohmann::json j = nlohmann::json::parse(text);
        NetworkConfig c;
        c.preset = j.at("preset").get<std::string>();
        c.conv1Filters = j.at("conv1_filters").get<std::uint32_t>();
        c.conv2Filters = j.at("conv2_filters").get<std::uint32_t>();
        c.kernel = j.at("kernel").get<std::uint32_t>();
        c.pool = j.at("pool").get<std::uint32_t>();
        c.hidden = j.at("hidden").get<std::uint32_t>();
        c.frameOffset = j.at("frame_offset").get<std::uint32_t>();
        c.largeWidth = j.at("large").at(0).get<std::uint32_t>();
        c.largeHeight = j.at("large").at(1).get<std::uint32_t>();
        c.smallWidth = j.at("small").at(0).get<std::uint32_t>();
        c.smallHeight = j.at("small").at(1).get<std::uint32_t>();
        c.sharedTowers = j.at("shared_towers").get<bool>();
        // Models written before the ablations were configurations have the paper's towers.
        c.convLayers = j.value("conv_layers", 2u);
        c.temporal = j.value("temporal", true);
        c.rest = j.value("rest", false);
        VKFACE_TRY(check(c));
        return c;
    } catch (const nlohmann::json::exception& e) {
        return makeError(fmt::format("the model's network configuration is not valid: {}", e.what()));
    }
}

const char* kindName(NetworkKind kind) {
    switch (kind) {
    case NetworkKind::MouthExpression:
        return "mouth";
    case NetworkKind::Neutral:
        return "neutral";
    case NetworkKind::EyeExpression:
        return "eye";
    }
    return "?";
}

Result<NetworkKind> kindByName(std::string_view name) {
    for (NetworkKind k : {NetworkKind::MouthExpression, NetworkKind::Neutral, NetworkKind::EyeExpression}) {
        if (name == kindName(k)) {
            return k;
        }
    }
    return makeError(fmt::format("unknown network '{}'; use mouth, neutral or eye", name));
}

std::uint32_t inputChannels(NetworkKind kind) {
    return kind == NetworkKind::EyeExpression ? 1 : 3;
}

std::uint32_t outputCount(NetworkKind kind) {
    switch (kind) {
    case NetworkKind::MouthExpression:
        return static_cast<std::uint32_t>(rig::kLowerFaceCount);
    case NetworkKind::Neutral:
        return 1;
    case NetworkKind::EyeExpression:
        return static_cast<std::uint32_t>(rig::kEyeCount);
    }
    return 0;
}

bool usesTwoFrames(NetworkKind kind) {
    return kind != NetworkKind::Neutral;
}

bool usesTwoFrames(NetworkKind kind, const NetworkConfig& config) {
    return usesTwoFrames(kind) && config.temporal;
}

bool usesRest(NetworkKind kind, const NetworkConfig& config) {
    return kind == NetworkKind::Neutral && config.rest;
}

std::uint32_t framePairs(NetworkKind kind, const NetworkConfig& config) {
    return usesTwoFrames(kind, config) || usesRest(kind, config) ? 2 : 1;
}

std::string restInput(bool large) {
    return large ? "rest.large" : "rest.small";
}

std::string restDifference(bool large) {
    return large ? "rest_diff.large" : "rest_diff.small";
}

std::string frameInput(bool previous, bool large) {
    return fmt::format("{}.{}", previous ? "frame_tk" : "frame_t", large ? "large" : "small");
}

std::string towerFeatures(bool previous, bool large) {
    return frameInput(previous, large) + ".features";
}

std::string networkOutput(NetworkKind kind) {
    return kind == NetworkKind::Neutral ? "expressive_logit" : "weights";
}

Result<graph::Graph> buildNetwork(NetworkKind kind, const NetworkConfig& c, std::uint32_t seed) {
    VKFACE_TRY(check(c));
    if (c.rest && kind != NetworkKind::Neutral) {
        return makeError(fmt::format("only the neutral network takes the rest reference (rest), not the {} network",
                                     kindName(kind)));
    }
    if (c.rest && c.sharedTowers) {
        return makeError("a neutral network with the rest reference has separate towers (shared_towers off)");
    }
    Weights rng(seed);
    graph::Graph g;
    g.name = fmt::format("vkface {} network", kindName(kind));
    const std::uint32_t channels = inputChannels(kind);
    const std::int64_t k = c.kernel;
    const std::map<std::string, Attribute> convAttributes = {
        {"kernel_shape", Ints{k, k}}, {"strides", Ints{1, 1}}, {"pads", Ints{0, 0, 0, 0}}};
    const std::map<std::string, Attribute> pool = {{"kernel_shape", Ints{c.pool, c.pool}},
                                                   {"strides", Ints{c.pool, c.pool}}};
    std::vector<std::string> features;
    std::uint64_t featureCount = 0;
    const bool rest = usesRest(kind, c);
    const std::vector<bool> frames =
        framePairs(kind, c) == 2 ? std::vector<bool>{false, true} : std::vector<bool>{false};
    if (rest) {
        g.initializers[kRestNegate].dims = {1};
        g.initializers[kRestNegate].values = {-1.0f};
    }
    for (bool previous : frames) {
        for (bool large : {true, false}) {
            const std::vector<std::int64_t> dims{1, channels, large ? c.largeHeight : c.smallHeight,
                                                 large ? c.largeWidth : c.smallWidth};
            // The second pair of a rest network: its towers read frame t - rest, made here in the graph.
            const bool difference = rest && previous;
            const std::string in = difference ? restDifference(large) : frameInput(previous, large);
            if (difference) {
                const std::string negated = restInput(large) + ".negated";
                g.inputs.push_back({restInput(large), dims});
                g.nodes.push_back({negated, "Mul", {restInput(large), kRestNegate}, {negated}, {}});
                g.nodes.push_back({in, "Add", {frameInput(false, large), negated}, {in}, {}});
            } else {
                g.inputs.push_back({in, dims});
            }
            const std::string tower = c.sharedTowers ? std::string(large ? "large" : "small") : in;
            std::string x = in;
            std::uint32_t inChannels = channels;
            for (std::uint32_t layer = 1; layer <= c.convLayers; ++layer) {
                const std::uint32_t filters = layer == 1 ? c.conv1Filters : c.conv2Filters;
                const std::string conv = fmt::format(".conv{}", layer), relu = fmt::format(".relu{}", layer);
                const std::string w = tower + conv + ".weight", b = tower + conv + ".bias";
                const std::uint64_t fanIn = std::uint64_t(inChannels) * k * k;
                if (!g.initializers.count(w)) {
                    g.initializers[w] = rng.weight({filters, inChannels, k, k}, fanIn);
                    g.initializers[b] = rng.bias(filters, fanIn);
                }
                g.nodes.push_back({in + conv, "Conv", {x, w, b}, {in + conv}, convAttributes});
                g.nodes.push_back({in + relu, "Relu", {in + conv}, {in + relu}, {}});
                x = in + relu;
                if (layer == 1) {
                    g.nodes.push_back({in + ".pool", "MaxPool", {x}, {in + ".pool"}, pool});
                    x = in + ".pool";
                }
                inChannels = filters;
            }
            g.nodes.push_back(
                {in + ".flatten", "Flatten", {x}, {towerFeatures(previous, large)}, {{"axis", std::int64_t(1)}}});
            features.push_back(towerFeatures(previous, large));
            featureCount += towerFeaturesCount(c, large);
        }
    }
    g.nodes.push_back({"concat", "Concat", features, {"features"}, {{"axis", std::int64_t(1)}}});

    const std::uint32_t outputs = outputCount(kind);
    const std::uint64_t widths[] = {featureCount, c.hidden, c.hidden};
    const std::uint32_t outs[] = {c.hidden, c.hidden, outputs};
    std::string x = "features";
    for (int i = 0; i < 3; ++i) {
        const std::string name = fmt::format("fc{}", i + 1);
        g.initializers[name + ".weight"] = rng.weight({outs[i], std::int64_t(widths[i])}, widths[i]);
        g.initializers[name + ".bias"] = rng.bias(outs[i], widths[i]);
        const std::string y = i == 2 ? networkOutput(kind) : name;
        g.nodes.push_back({name, "Gemm", {x, name + ".weight", name + ".bias"}, {y}, {{"transB", std::int64_t(1)}}});
        x = y;
        if (i < 2) {
            g.nodes.push_back({name + ".relu", "Relu", {y}, {y + ".relu"}, {}});
            x = y + ".relu";
        }
    }
    g.outputs.push_back({networkOutput(kind), {1, outputs}});

    std::vector<std::string> names;
    if (kind == NetworkKind::Neutral) {
        names = {"expressive"};
    } else {
        for (const rig::Blendshape& s : kind == NetworkKind::MouthExpression ? rig::lowerFace() : rig::eyeRegion()) {
            names.emplace_back(s.name);
        }
    }
    g.metadata[graph::kMetaOutputNames] = graph::joinNames(names);
    g.metadata[graph::kMetaNetwork] = kindName(kind);
    g.metadata[graph::kMetaConfig] = toJson(c);
    VKFACE_TRY(g.validate());
    return g;
}

Result<NetworkKind> networkKind(const graph::Graph& g) {
    auto it = g.metadata.find(graph::kMetaNetwork);
    if (it == g.metadata.end()) {
        return makeError(fmt::format("the model '{}' does not say which network it is (metadata '{}'); write it "
                                     "with vkface model init",
                                     g.name, graph::kMetaNetwork));
    }
    return kindByName(it->second);
}

Result<NetworkConfig> networkConfig(const graph::Graph& g) {
    auto it = g.metadata.find(graph::kMetaConfig);
    if (it == g.metadata.end()) {
        return makeError(
            fmt::format("the model '{}' carries no network configuration (metadata '{}')", g.name, graph::kMetaConfig));
    }
    return configFromJson(it->second);
}

} // namespace vkface::face
