// 2-D convolution (ONNX Conv with group 1): NCHW float input and output, OIHW weights, optional bias,
// fused ReLU and fused max pool (ONNX MaxPool whose window is its stride, unpadded, floor mode). Phases: create
// (pipeline specialised for the shapes), upload (weights repacked for the kernel), record.
#pragma once

#include "engine/recorder.hpp"

#include <optional>
#include <span>

namespace vkface::ops {

// Convolutions one dispatch can hold (instances of one op: Conv2d::record).
inline constexpr std::uint32_t kConv2dMaxInstances = 4;

struct Conv2dConfig {
    std::uint32_t inChannels = 1, inHeight = 1, inWidth = 1;
    std::uint32_t outChannels = 1;
    std::uint32_t kernelH = 1, kernelW = 1;
    std::uint32_t strideH = 1, strideW = 1;
    std::uint32_t padTop = 0, padLeft = 0, padBottom = 0, padRight = 0;
    std::uint32_t dilationH = 1, dilationW = 1;
    bool relu = false;
    // A max pool of poolH x poolW windows at that stride applied to the (ReLU's) output; 1 x 1: none.
    std::uint32_t poolH = 1, poolW = 1;
    // Sets of weights and biases the op holds, for instances of these shapes that share a dispatch (the towers
    // of frame t and frame t-k): each instance names the set it uses. At most kConv2dMaxInstances.
    std::uint32_t weightSets = 1;
    // Weight storage: fp32 or fp16 (fp32 arithmetic either way). Int8 is for fully connected layers only.
    Precision precision = Precision::Fp32;

    bool operator==(const Conv2dConfig&) const = default;

    std::uint32_t outHeight() const; // of the convolution
    std::uint32_t outWidth() const;
    std::uint32_t resultHeight() const { return outHeight() / poolH; } // what the op writes: pooled, or not
    std::uint32_t resultWidth() const { return outWidth() / poolW; }
    // Convolution outputs the result reads (a floor-mode pool leaves the last rows or columns out).
    std::uint32_t usedHeight() const { return resultHeight() * poolH; }
    std::uint32_t usedWidth() const { return resultWidth() * poolW; }
    bool pooled() const { return poolH > 1 || poolW > 1; }
    Shape outputShape(std::uint32_t batch) const { return {batch, outChannels, resultHeight(), resultWidth()}; }
    Shape inputShape(std::uint32_t batch) const { return {batch, inChannels, inHeight, inWidth}; }
};

// Work per invocation; chosen per shape and device (conv2dTiling), overridable for tuning.
struct Conv2dTiling {
    std::uint32_t outputsPerRow = 4; // consecutive output columns per invocation (a multiple of poolW)
    std::uint32_t channelVec4s = 1;  // output channels per invocation, in fours
    std::uint32_t workgroupSize = 0; // invocations per workgroup; 0: the smallest that holds a channel group
    bool texelWeights = true;        // read weights through a uniform texel buffer (where they fit one view)
    bool texelInput = true;          // read the input through a texel view (where one item fits one view)
    bool unrollRows = false;         // the kernel's rows straight-line inside the input-channel loop
};
Conv2dTiling conv2dTiling(const Conv2dConfig& config, const DeviceContext& device);

class Conv2d {
public:
    static Result<Conv2d> create(DeviceContext& device, const Conv2dConfig& config, std::string_view name);
    static Result<Conv2d> create(DeviceContext& device, const Conv2dConfig& config, const Conv2dTiling& tiling,
                                 std::string_view name);

    // weights: OIHW (outChannels x inChannels x kernelH x kernelW) for each weight set in turn; bias:
    // outChannels values per set, or empty for none.
    Result<void> upload(std::span<const float> weights, std::span<const float> bias);

    // Weights that live on the device and change there (training) are packed by a kernel instead: where they
    // come from.
    enum class WeightSource {
        Oihw,          // this convolution's OIHW weights and its bias
        InputGradient, // the OIHW weights of the convolution whose input gradient this one is (no bias)
    };
    // Instead of upload: the op's weight storage (zeros) and the packing kernel, fp32 only.
    Result<void> allocateDeviceWeights(WeightSource source);
    // Packs set `set` from device tensors into the op's storage: weights as the source says (outChannels x
    // inChannels x kernel for Oihw, inChannels x outChannels x kernel for InputGradient) and the bias
    // (outChannels floats; nullopt: zero). Every set lies in one buffer: the packs of two sets need a compute
    // barrier between them, as do a pack and the dispatches that read what it writes.
    void recordUpload(Recorder& recorder, std::uint32_t set, const TensorView& weights,
                      const std::optional<TensorView>& bias) const;
    void record(Recorder& recorder, const TensorView& input, const TensorView& output) const;

    // One convolution of the op's shapes: its input, its output and the weight set it uses.
    struct Instance {
        TensorView input, output;
        std::uint32_t weightSet = 0;
    };
    // Records the instances in as few dispatches as their views allow: instances whose inputs share a buffer,
    // whose outputs share a buffer, with the same batch and strides, and whose spans fit one binding, go in
    // one dispatch (up to kConv2dMaxInstances); the others get their own. The instances must be independent:
    // none may read or write what another writes (the planner's siblings are).
    void record(Recorder& recorder, std::span<const Instance> instances) const;

    const Conv2dConfig& config() const { return config_; }
    const Conv2dTiling& tiling() const { return tiling_; }
    std::uint64_t flops(std::uint32_t batch) const; // of the outputs computed (with a pool, those it reads)
    std::uint64_t weightBytes() const { return weights_.size() + bias_.size(); }

private:
    std::uint32_t paddedOutChannels() const; // to whole channel groups
    bool rowVec4() const;                    // the input read as vec4 texels (see conv2d.comp ROW_VEC4)
    std::uint32_t rowWords() const;          // 16-byte weight words per channel group and kernel row
    std::size_t packedWordCount() const;     // 16-byte words of the packed weights, all sets
    void recordGroup(Recorder& recorder, std::span<const Instance> instances) const; // one dispatch (or a run)

    DeviceContext* device_ = nullptr;
    Conv2dConfig config_;
    Conv2dTiling tiling_;
    std::string name_;
    ComputePipeline pipeline_;
    ComputePipeline pack_; // with allocateDeviceWeights
    Buffer weights_;
    Buffer bias_;
    TexelView weightTexels_; // over weights_, or over bias_ as a placeholder when !texelWeights
    TexelView placeholder_;  // a float view over bias_ for the input's texel binding when !texelInput
};

// Checks a configuration (sizes positive, the output non-empty); the error names the problem.
Result<void> validate(const Conv2dConfig& config);

} // namespace vkface::ops
