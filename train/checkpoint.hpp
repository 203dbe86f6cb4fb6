// A training checkpoint: a folder holding the model after an epoch (model-epochNNNN.onnx, the graph inference
// loads) and state.bin, the rest of what training needs to go on as if it had not stopped: AdaGrad's
// accumulators, the epochs done, the steps taken, the shuffling RNG, the network and configuration.
//
// state.bin is the commit point: it is written last, beside itself and renamed (core/files.hpp), and it names
// its model file with that file's size and hash; the previous epoch's model is removed only after. A crash at
// any moment leaves a state.bin with the model it names. A state.bin that is cut short, altered, from another
// program, or whose model file is missing or differs is refused with a message naming the file.
//
// state.bin: "VKFTRAIN" and a little-endian u32 version, a u64 length and that much JSON, the accumulators as
// little-endian floats (all parameters in name order), and a u64 FNV-1a hash of everything before it.
#pragma once

#include "engine/graph.hpp"
#include "face/networks.hpp"

#include <filesystem>

namespace vkface::train {

struct TrainingState {
    face::NetworkKind kind = face::NetworkKind::MouthExpression;
    std::uint32_t epochsDone = 0;
    std::uint32_t epochs = 0; // planned, for the schedule
    std::uint64_t step = 0;   // batches trained
    std::uint64_t stepsPerEpoch = 0;
    std::uint32_t seed = 0;
    std::string rng; // the shuffling RNG (std::mt19937_64), as its stream text
    std::vector<float> accumulators;
};

struct Checkpoint {
    TrainingState state;
    graph::Graph model;
    std::filesystem::path modelFile;
};

// Writes the checkpoint of `model` and `state` into `folder` (created if missing).
Result<void> writeCheckpoint(const std::filesystem::path& folder, const graph::Graph& model,
                             const TrainingState& state);
// Reads and checks a checkpoint folder.
Result<Checkpoint> readCheckpoint(const std::filesystem::path& folder);

} // namespace vkface::train
