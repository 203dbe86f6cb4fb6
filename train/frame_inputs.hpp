// A batch of dataset frames as one network's inputs (train/CONTRACT: the stored image's camera field, resized
// by ops::Preprocess with antialiasing to the network's large and small inputs, value / 255), on the device.
//
// load() decodes the frames of a batch (frame t of each item and, for two-frame networks, the frame k earlier
// in its sequence) into a host-visible staging buffer; the recording copies them to the device and writes one
// batch item per frame and scale into the views it is given. The recording depends only on the batch size,
// so it is made once and submitted again after each load(). One thread at a time.
#pragma once

#include "engine/ops/preprocess.hpp"
#include "face/networks.hpp"
#include "synth/dataset.hpp"

#include <map>
#include <span>
#include <string>
#include <vector>

namespace vkface::train {

class FrameInputs {
public:
    // For network `kind` of configuration `config` on `camera`'s frames, `batch` items at a time; with
    // `twoFrames`, also frame t-k (config.frameOffset).
    static Result<FrameInputs> create(DeviceContext& device, const synth::Dataset& dataset, synth::Camera camera,
                                      face::NetworkKind kind, const face::NetworkConfig& config, bool twoFrames,
                                      std::uint32_t batch);

    // Decodes frames `indices` (at most batch(); fewer leave the rest of the batch as it was); an error names
    // a damaged image file.
    Result<void> load(std::span<const std::uint64_t> indices);
    // The copy of the loaded frames and their preprocessing into `inputs` (by input name, frameInput(): one
    // view of batch() items per network input), ended by a barrier that makes the inputs visible to compute.
    void record(Recorder& recorder, const std::map<std::string, TensorView>& inputs) const;

    // The names of the inputs the network reads (two or four).
    const std::vector<std::string>& inputNames() const { return names_; }
    std::uint32_t batch() const { return batch_; }

private:
    FrameInputs() = default;

    const synth::Dataset* dataset_ = nullptr;
    synth::Camera camera_ = synth::Camera::Mouth;
    std::uint32_t batch_ = 0, frameOffset_ = 0;
    bool twoFrames_ = false;
    ops::FrameLayout frame_; // one stored image
    ops::Crop field_;
    std::vector<std::string> names_;
    ops::Preprocess large_, small_;
    Buffer staging_; // batch x (1 or 2) stored images: frame t of every item, then frame t-k of every item
    Buffer frames_;
};

} // namespace vkface::train
