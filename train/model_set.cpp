// Loading and checking the networks to evaluate (evaluation.hpp ModelSet).
#include "train/evaluation.hpp"

#include "engine/onnx.hpp"

#include <fmt/format.h>

namespace vkface::train {

namespace {

namespace fs = std::filesystem;

constexpr std::pair<const char*, face::NetworkKind> kFolderFiles[] = {
    {"mouth.onnx", face::NetworkKind::MouthExpression},
    {"neutral.onnx", face::NetworkKind::Neutral},
    {"eye.onnx", face::NetworkKind::EyeExpression},
};

std::string dimsText(const std::vector<std::int64_t>& dims) {
    std::string s;
    for (std::size_t i = 0; i < dims.size(); ++i) {
        s += (i ? "x" : "") + (i == 0 ? std::string("N") : std::to_string(dims[i]));
    }
    return s;
}

} // namespace

const LoadedNetwork* ModelSet::find(face::NetworkKind kind) const {
    for (const LoadedNetwork& n : networks) {
        if (n.kind == kind) {
            return &n;
        }
    }
    return nullptr;
}

Result<LoadedNetwork> checkNetwork(graph::Graph graph, std::string file) {
    Result<face::NetworkKind> kind = face::networkKind(graph);
    if (!kind) {
        return makeError(fmt::format("{}: {}", file, kind.error().message));
    }
    Result<face::NetworkConfig> config = face::networkConfig(graph);
    if (!config) {
        return makeError(fmt::format("{}: {}", file, config.error().message));
    }
    const face::NetworkConfig& c = *config;
    const std::uint32_t channels = face::inputChannels(*kind);
    // Expression networks of the current frame only are a configuration too (the paper's Figure 13): the
    // graph's inputs say which it is.
    const bool twoFrames = face::usesTwoFrames(*kind) &&
                           std::any_of(graph.inputs.begin(), graph.inputs.end(), [](const graph::ValueInfo& v) {
                               return v.name == face::frameInput(true, true) || v.name == face::frameInput(true, false);
                           });
    const bool rest = face::usesRest(*kind, c);
    for (bool previous : {false, true}) {
        if (previous && !twoFrames && !rest) {
            continue;
        }
        for (bool large : {true, false}) {
            // A rest network's second pair of inputs is the wearer's rest reference.
            const std::string name = previous && rest ? face::restInput(large) : face::frameInput(previous, large);
            const std::vector<std::int64_t> expected = {1, channels, large ? c.largeHeight : c.smallHeight,
                                                        large ? c.largeWidth : c.smallWidth};
            const auto it = std::find_if(graph.inputs.begin(), graph.inputs.end(),
                                         [&](const graph::ValueInfo& v) { return v.name == name; });
            if (it == graph.inputs.end()) {
                return makeError(fmt::format("{}: a {} network needs the input '{}', which the model does not have",
                                             file, face::kindName(*kind), name));
            }
            if (it->dims.size() != 4 || !std::equal(it->dims.begin() + 1, it->dims.end(), expected.begin() + 1)) {
                return makeError(fmt::format("{}: input '{}' is {}, but a {} network of its configuration reads {} "
                                             "({}-channel frames at {}x{})",
                                             file, name, dimsText(it->dims), face::kindName(*kind), dimsText(expected),
                                             channels, expected[3], expected[2]));
            }
        }
    }
    const std::string out = face::networkOutput(*kind);
    const auto it = std::find_if(graph.outputs.begin(), graph.outputs.end(),
                                 [&](const graph::ValueInfo& v) { return v.name == out; });
    if (it == graph.outputs.end() ||
        (it->dims.size() >= 2 && it->dims[1] != static_cast<std::int64_t>(face::outputCount(*kind)))) {
        return makeError(fmt::format("{}: a {} network gives its {} values as the output '{}', which the model does "
                                     "not have in that size",
                                     file, face::kindName(*kind), face::outputCount(*kind), out));
    }
    if (Result<void> valid = graph.validate(); !valid) {
        return makeError(fmt::format("{}: {}", file, valid.error().message));
    }
    return LoadedNetwork{*kind, c, twoFrames, std::move(graph), std::move(file)};
}

Result<ModelSet> loadModels(const fs::path& path, std::span<const face::NetworkKind> only) {
    ModelSet set;
    set.source = path.string();
    std::error_code ec;
    if (fs::is_directory(path, ec)) {
        for (const auto& [file, kind] : kFolderFiles) {
            if (!only.empty() && std::find(only.begin(), only.end(), kind) == only.end()) {
                continue;
            }
            const fs::path p = path / file;
            if (!fs::is_regular_file(p, ec)) {
                return makeError(fmt::format("--model {}: the folder has no {}; a model folder holds mouth.onnx, "
                                             "neutral.onnx and eye.onnx (or give one .onnx file)",
                                             path.string(), file));
            }
            VKFACE_ASSIGN(graph::Graph g, loadOnnx(p));
            VKFACE_ASSIGN(LoadedNetwork n, checkNetwork(std::move(g), p.string()));
            if (n.kind != kind) {
                return makeError(fmt::format("{} is a {} network, but a model folder's {} must be the {} network",
                                             p.string(), face::kindName(n.kind), file, face::kindName(kind)));
            }
            set.networks.push_back(std::move(n));
        }
        return set;
    }
    if (!fs::is_regular_file(path, ec)) {
        return makeError(fmt::format("--model {}: no such file or folder", path.string()));
    }
    VKFACE_ASSIGN(graph::Graph g, loadOnnx(path));
    VKFACE_ASSIGN(LoadedNetwork n, checkNetwork(std::move(g), path.string()));
    set.networks.push_back(std::move(n));
    return set;
}

} // namespace vkface::train
