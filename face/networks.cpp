#include "face/networks.hpp"

#include "rig/rig.hpp"

#include <cmath>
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

std::uint32_t convOut(std::uint32_t in, std::uint32_t kernel) {
    return in >= kernel ? in - kernel + 1 : 0;
}

// Elements of one tower's flattened output.
std::uint64_t towerFeaturesCount(const NetworkConfig& c, bool large) {
    const std::uint32_t w = large ? c.largeWidth : c.smallWidth, h = large ? c.largeHeight : c.smallHeight;
    const std::uint32_t w2 = convOut(convOut(w, c.kernel) / c.pool, c.kernel);
    const std::uint32_t h2 = convOut(convOut(h, c.kernel) / c.pool, c.kernel);
    return std::uint64_t(c.conv2Filters) * w2 * h2;
}

Result<void> check(const NetworkConfig& c) {
    if (c.conv1Filters == 0 || c.conv2Filters == 0 || c.hidden == 0 || c.kernel == 0 || c.pool == 0 ||
        c.frameOffset == 0 || c.frameOffset > 64) {
        return makeError("a network configuration needs positive filter counts, hidden size, kernel and pool, and a "
                         "frame offset k from 1 to 64");
    }
    if (towerFeaturesCount(c, true) == 0 || towerFeaturesCount(c, false) == 0) {
        return makeError(fmt::format("a {}x{} kernel with {}x{} pooling leaves nothing of a {}x{} input", c.kernel,
                                     c.kernel, c.pool, c.pool, c.smallWidth, c.smallHeight));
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

Result<NetworkConfig> configByName(std::string_view name) {
    if (name == "paper") {
        return paperConfig();
    }
    if (name == "small") {
        return smallConfig();
    }
    return makeError(fmt::format("unknown network configuration '{}'; use paper or small", name));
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
                        {"shared_towers", c.sharedTowers}};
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
    Weights rng(seed);
    graph::Graph g;
    g.name = fmt::format("vkface {} network", kindName(kind));
    const std::uint32_t channels = inputChannels(kind);
    const std::int64_t k = c.kernel;
    const std::map<std::string, Attribute> conv = {
        {"kernel_shape", Ints{k, k}}, {"strides", Ints{1, 1}}, {"pads", Ints{0, 0, 0, 0}}};
    const std::map<std::string, Attribute> pool = {{"kernel_shape", Ints{c.pool, c.pool}},
                                                   {"strides", Ints{c.pool, c.pool}}};
    std::vector<std::string> features;
    std::uint64_t featureCount = 0;
    const std::vector<bool> frames = usesTwoFrames(kind) ? std::vector<bool>{false, true} : std::vector<bool>{false};
    for (bool previous : frames) {
        for (bool large : {true, false}) {
            const std::string in = frameInput(previous, large);
            g.inputs.push_back(
                {in, {1, channels, large ? c.largeHeight : c.smallHeight, large ? c.largeWidth : c.smallWidth}});
            const std::string tower = c.sharedTowers ? std::string(large ? "large" : "small") : in;
            const std::string w1 = tower + ".conv1.weight", b1 = tower + ".conv1.bias";
            const std::string w2 = tower + ".conv2.weight", b2 = tower + ".conv2.bias";
            if (!g.initializers.count(w1)) {
                g.initializers[w1] = rng.weight({c.conv1Filters, channels, k, k}, std::uint64_t(channels) * k * k);
                g.initializers[b1] = rng.bias(c.conv1Filters, std::uint64_t(channels) * k * k);
                g.initializers[w2] =
                    rng.weight({c.conv2Filters, c.conv1Filters, k, k}, std::uint64_t(c.conv1Filters) * k * k);
                g.initializers[b2] = rng.bias(c.conv2Filters, std::uint64_t(c.conv1Filters) * k * k);
            }
            g.nodes.push_back({in + ".conv1", "Conv", {in, w1, b1}, {in + ".conv1"}, conv});
            g.nodes.push_back({in + ".relu1", "Relu", {in + ".conv1"}, {in + ".relu1"}, {}});
            g.nodes.push_back({in + ".pool", "MaxPool", {in + ".relu1"}, {in + ".pool"}, pool});
            g.nodes.push_back({in + ".conv2", "Conv", {in + ".pool", w2, b2}, {in + ".conv2"}, conv});
            g.nodes.push_back({in + ".relu2", "Relu", {in + ".conv2"}, {in + ".relu2"}, {}});
            g.nodes.push_back({in + ".flatten",
                               "Flatten",
                               {in + ".relu2"},
                               {towerFeatures(previous, large)},
                               {{"axis", std::int64_t(1)}}});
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
