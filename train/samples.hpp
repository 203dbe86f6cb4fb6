// Training samples of one network from a dataset (synth/dataset.hpp), held in memory: every frame a sample
// needs decoded once, as the stored 8-bit image, and each sample's target (CONTRACT: the rig's mouth shapes
// in rig order for the mouth network, the eye-region shapes for the eye network, 1 - neutral for the neutral
// network, whose output is the logit that the mouth is expressive).
//
// BatchSource turns a batch of samples into the network's inputs on the device: the frames (t, and t-k for
// expression networks) copied into one upload buffer, then ops::Preprocess resamples each camera field
// (storedLayout's field rect) to both scales, one batch item each, as face::FaceModel does with a live frame.
#pragma once

#include "engine/ops/augment.hpp"
#include "engine/ops/preprocess.hpp"
#include "synth/dataset.hpp"
#include "train/trainable_network.hpp"

#include <functional>
#include <random>

namespace vkface::train {

struct Sample {
    std::uint32_t frame = 0;    // slot of frame t in SampleSet::pixels
    std::uint32_t previous = 0; // slot of frame t-k, or of the rest reference's neutral frame (a neutral network
                                // with config.rest); frame t's own for networks on one frame
};

struct SampleSet {
    synth::Camera camera = synth::Camera::Mouth;
    synth::StoredLayout layout;
    std::uint32_t channels = 3;
    std::uint32_t outputs = 0;
    std::vector<std::uint8_t> pixels; // decoded frames, end to end
    std::vector<Sample> samples;
    std::vector<float> targets; // samples x outputs
    std::uint64_t frameBytes() const { return std::uint64_t(layout.width) * layout.height * channels; }
    std::size_t size() const { return samples.size(); }
    std::span<const float> target(std::size_t i) const { return std::span(targets).subspan(i * outputs, outputs); }
};

// Which sequences of a dataset become samples.
enum class SequenceFilter { All, Training, HeldOut };

// Reads the samples of `kind`'s network (frame offset from `config`) from the dataset's sequences that pass
// the filter. `progress(done, total)` is called as frames are decoded. An error names a damaged frame, or says
// that the dataset lacks the network's camera or has no such sequences.
// With `stride` n, every n-th frame of each sequence is a sample (neighbouring frames are nearly alike; their
// t-k frames are still the dataset's own). With `segments` (synth::Dataset::segmentOf's names), only frames
// inside script segments of those kinds are samples (the paper's Table 1: trained on expressions, on sentences,
// on both); empty takes every frame.
Result<SampleSet> loadSamples(const synth::Dataset& dataset, face::NetworkKind kind, const face::NetworkConfig& config,
                              SequenceFilter filter,
                              const std::function<void(std::uint64_t, std::uint64_t)>& progress = {},
                              std::uint32_t stride = 1, const std::vector<std::string>& segments = {});

// Appends `more`'s samples to `set` (training on several datasets at once, e.g. one per recorded session); both
// must be of the same camera, stored layout and network outputs, and `set`'s frame slots must stay within 32 bits.
Result<void> appendSamples(SampleSet& set, SampleSet&& more);

// The segment kinds a dataset's frames can lie in, for checking a --segments list.
const std::vector<std::string>& segmentKinds();

// With augmentation (training), the mapping is ops::Augment's instead, with parameters drawn per batch
// (ops::drawAugment: the paper's small shifts, rotations and rescaling, never a mirror, and brightness, contrast
// and noise); the two frames of a sample share its geometry. Its identity is Preprocess's mapping.
class BatchSource {
public:
    static Result<BatchSource> create(DeviceContext& device, TrainableNetwork& network, const SampleSet& set,
                                      bool augment = false);

    // Uploads the frames and targets of `batch` (at most network.batch() sample indices; the rest of the batch
    // repeats the last one) for the next record(); with augmentation, draws the batch's from `rng`.
    Result<void> stage(std::span<const std::uint32_t> batch, std::mt19937_64* rng = nullptr);
    // Records the preprocessing of the staged frames into the network's inputs (ending with a barrier).
    void record(Recorder& recorder) const;

private:
    DeviceContext* device_ = nullptr;
    TrainableNetwork* network_ = nullptr;
    const SampleSet* set_ = nullptr;
    std::vector<ops::Preprocess> scales_; // copies of the large scale's op, then of the small's
    std::vector<ops::Augment> augment_;   // large, small (with augmentation)
    Buffer frames_;
    std::vector<std::uint8_t> staging_;
    std::vector<float> targets_;
};

} // namespace vkface::train
