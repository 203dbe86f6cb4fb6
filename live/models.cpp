#include "live/models.hpp"

#include "engine/onnx.hpp"

#include <fmt/format.h>

namespace vkface::live {

namespace {

constexpr const char* kFiles[] = {"mouth.onnx", "neutral.onnx", "eye.onnx"};

Result<graph::Graph> loadKind(const std::filesystem::path& folder, const char* file, face::NetworkKind kind) {
    const std::filesystem::path path = folder / file;
    VKFACE_ASSIGN(graph::Graph g, loadOnnx(path));
    Result<face::NetworkKind> found = face::networkKind(g);
    if (!found || *found != kind) {
        return makeError(fmt::format("{} is not a {} network (its metadata says {}); `vkface model info {}` shows it",
                                     path.string(), face::kindName(kind),
                                     found ? face::kindName(*found) : "nothing of its kind", path.string()));
    }
    return g;
}

} // namespace

std::filesystem::path defaultModelFolder() {
    return "models";
}

bool holdsModels(const std::filesystem::path& folder) {
    std::error_code ec;
    for (const char* f : kFiles) {
        if (!std::filesystem::is_regular_file(folder / f, ec)) {
            return false;
        }
    }
    return true;
}

Result<LoadedNetworks> loadNetworks(const ModelSpec& spec) {
    LoadedNetworks out;
    if (spec.model == "random") {
        VKFACE_ASSIGN(face::NetworkConfig config, face::configByName(spec.config));
        VKFACE_ASSIGN(out.networks, face::buildFaceNetworks(config, spec.seed));
        out.random = true;
        out.description = fmt::format("RANDOM WEIGHTS ({} configuration, seed {}): no trained model is in use, so "
                                      "the weights it outputs mean nothing",
                                      spec.config, spec.seed);
        return out;
    }
    const std::filesystem::path folder = spec.model;
    if (!holdsModels(folder)) {
        return makeError(fmt::format("--model {}: the folder must hold mouth.onnx, neutral.onnx and eye.onnx "
                                     "(`vkface model init` writes networks of the right shape); or give --model random",
                                     spec.model));
    }
    VKFACE_ASSIGN(out.networks.mouth, loadKind(folder, kFiles[0], face::NetworkKind::MouthExpression));
    VKFACE_ASSIGN(out.networks.neutral, loadKind(folder, kFiles[1], face::NetworkKind::Neutral));
    VKFACE_ASSIGN(out.networks.eye, loadKind(folder, kFiles[2], face::NetworkKind::EyeExpression));
    out.description = fmt::format("trained models from {}", folder.string());
    return out;
}

} // namespace vkface::live
