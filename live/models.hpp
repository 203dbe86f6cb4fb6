// The face networks `vkface run` uses: trained ONNX models (a folder with mouth.onnx, neutral.onnx and
// eye.onnx, the default being the repository's models/ once training ships them), or, until then, networks
// with random weights from a seed, of the shape the trained models ship in (face::shippedConfig()) unless
// another configuration is asked for: they run at the shipped models' cost, but their output means nothing.
// Which one is in use is always said.
#pragma once

#include "face/face_model.hpp"

#include <filesystem>
#include <functional>
#include <string>

namespace vkface::live {

struct ModelSpec {
    // A folder holding mouth.onnx, neutral.onnx and eye.onnx, or "random".
    std::string model = "random";
    std::string config = "shipped"; // for random weights: "shipped", "paper" or "small"
    std::uint32_t seed = 1;         // for random weights
};

struct LoadedNetworks {
    face::FaceNetworks networks;
    std::string description;
    bool random = false;
};

// The default model folder when --model is not given: models/ beside the build, if it holds all three files.
std::filesystem::path defaultModelFolder();
bool holdsModels(const std::filesystem::path& folder);

Result<LoadedNetworks> loadNetworks(const ModelSpec& spec);

} // namespace vkface::live
