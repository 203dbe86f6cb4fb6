// The evaluation's pictures (the paper's Figures 17 and 18), as PNGs written whole or not at all
// (core/image_file.hpp).
//
// writeSortedStrip: the evaluated frames sorted by one predicted weight (the gated value for mouth shapes
// where the neutral network ran), `count` of them at evenly spaced ranks from the lowest to the highest, each
// the camera's field at twice its stored size with the predicted and the true value under it.
// writeEmbedding: a 2-D embedding of the predicted mouth weight vectors (gated where possible; the eye
// network's where no mouth network ran), each point coloured by what the frame was: the segment of the
// sequence's script it falls in (neutral, sentence, expression, eye expression) where the dataset describes
// one, else neutral or expressive from the labels.
#pragma once

#include "train/embedding.hpp"
#include "train/evaluation.hpp"

#include <filesystem>
#include <map>
#include <string>

namespace vkface::train {

struct StripFigure {
    std::string shape;
    std::vector<std::uint64_t> frames; // the frames shown, left to right
    std::vector<float> predicted, truth;
};
Result<StripFigure> writeSortedStrip(const std::filesystem::path& png, const synth::Dataset& dataset,
                                     const Evaluation& evaluation, const std::string& shape, std::uint32_t count = 10);

// What a frame was, for colouring: "neutral", "sentence", "expression", "eye-expression" or "expressive".
std::string frameActivity(const synth::Dataset& dataset, synth::Camera camera, std::uint64_t frame);

struct EmbeddingOptions {
    bool tsne = true;              // false: PCA
    std::uint32_t maxPoints = 800; // evenly spaced through the frames (t-SNE is O(n^2))
    TsneOptions tsneOptions;
};
struct EmbeddingFigure {
    std::string method; // "t-SNE" or "PCA"
    std::size_t points = 0;
    std::map<std::string, std::size_t> activities; // points per activity
};
Result<EmbeddingFigure> writeEmbedding(const std::filesystem::path& png, const synth::Dataset& dataset,
                                       const Evaluation& evaluation, const EmbeddingOptions& options = {});

} // namespace vkface::train
