// The neutral network with the wearer's rest reference (face/networks.hpp, config.rest), evaluated as the live
// model runs it: through each sequence frame by frame, the reference kept by the rule of face/rest_reference.hpp
// (started on the sequence's first frame, moved toward the frames the network calls neutral). Its logit for a
// frame depends on every frame of its sequence before it, so a sampled evaluation still runs whole sequences.
#pragma once

#include "face/rest_reference.hpp"
#include "synth/dataset.hpp"
#include "train/evaluation.hpp"

#include <functional>
#include <map>

namespace vkface::train {

// How many frames restLogits runs for `frames`: every frame of the sequences that hold them.
std::uint64_t restFrames(const synth::Dataset& dataset, const std::vector<std::uint64_t>& frames);

// The logit of each frame of `frames` (mouth camera frames of `dataset`), keyed by frame. The sequences that
// hold them run side by side, up to `batch` at once, from their first frames. `progress` gets the frames run.
Result<std::map<std::uint64_t, float>> restLogits(DeviceContext& device, const synth::Dataset& dataset,
                                                  const LoadedNetwork& model, const std::vector<std::uint64_t>& frames,
                                                  std::uint32_t batch, const face::RestReferenceOptions& rest,
                                                  const std::function<void(std::uint64_t)>& progress = {});

} // namespace vkface::train
