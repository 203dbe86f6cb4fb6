// Training-time data augmentation on the device (the paper's Section 5, "Data Augmentation"): a batch of stored
// 8-bit dataset frames (synth/dataset.hpp: 96x72, RGB or gray, back to back in one buffer) -> an NCHW float batch
// at one network input size, per item:
//   - geometry: the camera's field rect (the part of the stored frame the live camera sees) under a similarity
//     transform (shift, rotation, uniform scale; never a mirror), resampled with a triangle filter widened to
//     the downscale along each output axis (ops::Preprocess's antialias, turned with the rect);
//   - photometry: v = clamp((value / 255 - 0.5) * contrast + 0.5 + brightness + noise * n, 0, 1), n a unit
//     Gaussian-like variate per output element from a counter-based hash of the item's seed (augmentNoise in
//     kernels/training.h), so results are reproducible and a CPU reference computes the same noise.
// With identity parameters (AugmentParams{}) the output equals ops::Preprocess of the field rect (antialias on,
// the default Normalization) to float rounding: training and inference see the same images (tested: within 5e-6).
// One dispatch per batch and output scale; the per-item parameters live in a device buffer the host writes each
// batch (setItems).
#pragma once

#include "engine/ops/preprocess.hpp"
#include "engine/recorder.hpp"
#include "kernels/training.h"

#include <random>
#include <span>
#include <vector>

namespace vkface::ops {

// One item's augmentation, relative to the field rect. The default is the identity.
struct AugmentParams {
    float shiftX = 0.0f, shiftY = 0.0f; // the sampled rect's centre moves by these fractions of the field's size
    float rotation = 0.0f;              // radians: the sampled rect turned about its centre, x toward +y
    float scale = 1.0f;                 // the sampled rect's size over the field's (> 1 takes in more of the frame)
    float brightness = 0.0f;            // added, in value / 255
    float contrast = 1.0f;              // about mid-grey: (v - 0.5) * contrast + 0.5
    float noise = 0.0f;                 // standard deviation of the per-element noise, in value / 255
    std::uint32_t seed = 0;             // the noise's seed: the same seed and output size give the same noise
    // Filter taps from the field rect only (as Preprocess crops to it) where true; from the whole stored frame,
    // its margin included, where false (augmented items: the margin is what a shifted camera would see). Sample
    // centres outside the allowed rect are clamped into it (the edge repeats).
    bool withinField = true;
};

// Ranges that drawAugment draws from, uniformly: small geometric changes (as the paper's) and, because the
// synthetic user is clean, photometric ones. The defaults keep the sampled rect within the stored frame's 10%
// margin except at the corners of the most extreme draws (where the edge repeats).
struct AugmentRanges {
    float shift = 0.05f;      // |shiftX|, |shiftY| up to this fraction of the field (4 of 80 pixels across)
    float rotation = 0.0873f; // |rotation| up to 5 degrees
    float scale = 0.05f;      // scale in [1 / (1 + scale), 1 + scale], uniform in its logarithm
    float brightness = 0.06f; // |brightness| up to this
    float contrast = 0.15f;   // contrast in [1 - contrast, 1 + contrast]
    float noise = 0.02f;      // noise standard deviation in [0, noise] (5 of 255 levels)
};

// The augmentation of `samples` samples of `framesPerSample` frames each (an expression network's frames t and
// t - k: 2), frame-major as Augment::record's outputs: item k * samples + s is frame k of sample s. The frames of
// one sample share the geometry, brightness and contrast; each item has its own noise seed. Reproducible: the
// draws use the engine's bits directly, not the standard library's distributions (implementation-defined).
std::vector<AugmentParams> drawAugment(std::mt19937_64& rng, std::uint32_t samples, std::uint32_t framesPerSample,
                                       const AugmentRanges& ranges = {});

struct AugmentConfig {
    PixelFormat format = PixelFormat::Rgb8; // the stored frames: Rgb8 (3 output channels) or Gray8 (1)
    std::uint32_t frameWidth = 96, frameHeight = 72;
    Crop field{.x = 8, .y = 6, .width = 80, .height = 60}; // the camera's field within the stored frame
    std::uint32_t outWidth = 65, outHeight = 58;
    std::uint32_t maxItems = 128; // items one setItems may hold (all outputs of one dispatch together)
    // Read the frames through a texel view where they fit one (faster on CPU drivers), else as storage words.
    bool texelFrames = true;
};

// The device's record of one item (kernels/training.h), computed on the host; exposed for the CPU reference.
kernels::AugmentItem augmentItem(const AugmentConfig& config, std::uint32_t frame, const AugmentParams& params);

class Augment {
public:
    static Result<Augment> create(DeviceContext& device, const AugmentConfig& config, std::string_view name);

    // Item i reads frame frames[i] of the frame buffer, augmented by params[i]. Takes effect from the next
    // submission; call it while no recorded run that reads the items executes. The error says what is wrong
    // (sizes that differ, more than maxItems, a parameter out of its domain).
    Result<void> setItems(std::span<const std::uint32_t> frames, std::span<const AugmentParams> params);

    // One dispatch: with n = outputs[0].shape.n, items [k n, (k + 1) n) write outputs[k] (one or two outputs,
    // each n x channels x outHeight x outWidth: a network's frame t and frame t - k inputs). setItems must have
    // given at least outputs.size() * n items, and frameBuffer (frameBufferBytes long) must hold every frame
    // they read, frameBytes() apart from byte 0.
    void record(Recorder& recorder, VkBuffer frameBuffer, VkDeviceSize frameBufferBytes,
                std::span<const TensorView> outputs) const;

    const AugmentConfig& config() const { return config_; }
    std::uint32_t channels() const { return config_.format == PixelFormat::Gray8 ? 1u : 3u; }
    std::uint64_t frameBytes() const { return std::uint64_t(config_.frameWidth) * config_.frameHeight * channels(); }
    Shape outputShape(std::uint32_t batch) const { return {batch, channels(), config_.outHeight, config_.outWidth}; }

    static constexpr std::size_t kMaxOutputs = 2;

private:
    DeviceContext* device_ = nullptr;
    AugmentConfig config_;
    std::string name_;
    std::uint32_t items_ = 0;      // items set
    std::uint32_t maxFrame_ = 0;   // the largest frame index they read
    ComputePipeline pipelines_[2]; // [reads the frames through a texel view]
    Buffer itemBuffer_;            // maxItems kernels::AugmentItem
    Buffer placeholder_;           // bound as the second output where there is one output
};

} // namespace vkface::ops
