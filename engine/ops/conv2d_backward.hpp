// A convolution's batched forward and gradients for training (no dilation, no fused pool; a fused ReLU's
// gradient is ActivationBackward's, applied first):
//   y[n][co][oy][ox]   = b[co] + sum over ci, kh, kw of W[co][ci][kh][kw] x[n][ci][oy*s + kh - pad][ox*s + kw - pad]
//   dW[co][ci][kh][kw] = sum over n, oy, ox of dy[n][co][oy][ox] x[n][ci][oy*s + kh - pad][ox*s + kw - pad]
//   db[co]             = sum over n, oy, ox of dy[n][co][oy][ox]
//   dx[n][ci][y][x]    = sum over co, kh, kw of W[co][ci][kh][kw] dy[n][co][oy][ox], where (y, x) is read by
//                        output (oy, ox) through tap (kh, kw)
// The forward is the inference kernel (Conv2d) over the batch, and so is the input gradient at unit stride (a
// convolution of dy, padded by kernel - 1 - pad, with the weights transposed and turned by 180 degrees); a
// strided input gradient is an im2col matrix product whose patches are gathered on the fly (gemm.hpp). The
// weight and bias gradients are Conv2dWeightGrad's.
// Weights and their gradient are OIHW tensors. The op serves config.weightSets weight sets of the same shapes
// (the towers of frame t and frame t-k): it keeps each set packed for its kernels, and recordPack refreshes the
// packed copies from the OIHW tensors.
#pragma once

#include "engine/ops/conv2d.hpp"
#include "engine/ops/conv2d_weight_grad.hpp"
#include "engine/ops/gemm.hpp"

#include <optional>
#include <span>

namespace vkface::ops {

// One weight set's tensors: OIHW weights and outChannels bias values.
struct ConvWeights {
    TensorView weights, bias;
};

class Conv2dBackward {
public:
    // inputGradient false: a first layer, whose input (the data) needs no gradient; recordInputGrad is then
    // not available, and recordPack packs only what the forward reads.
    static Result<Conv2dBackward> create(DeviceContext& device, const Conv2dConfig& config, std::string_view name,
                                         bool inputGradient = true);

    // Copies every set's weights and bias (sets[i] is set i; all of them) into the op's own layouts. Record it
    // whenever they have changed (after each optimizer step) and a compute barrier after it, before the forward
    // or the input gradient that reads them.
    void recordPack(Recorder& recorder, std::span<const ConvWeights> sets) const;
    // y = conv(x, W) + b (ReLU'd where config.relu) for each instance, with its set's packed weights; instances
    // as Conv2d::record takes them (independent, sharing dispatches where they can).
    void recordForward(Recorder& recorder, std::span<const Conv2d::Instance> instances) const;
    void recordForward(Recorder& recorder, const TensorView& x, std::uint32_t set, const TensorView& y) const;
    // Writes dx (the input's shape) from dy (config.outputShape) and set `set`'s packed weights.
    void recordInputGrad(Recorder& recorder, const TensorView& dy, std::uint32_t set, const TensorView& dx) const;
    // x: the forward's input; dy: the gradient of the convolution's output; writes set `set`'s dWeights (OIHW)
    // and dBias (outChannels floats). Two dispatches with a barrier between them (Conv2dWeightGrad): calls for
    // different sets may follow one another without a barrier.
    void recordWeightGrad(Recorder& recorder, const TensorView& x, const TensorView& dy, std::uint32_t set,
                          const TensorView& dWeights, const TensorView& dBias) const;

    const Conv2dConfig& config() const { return config_; }

private:
    Conv2dConfig config_;
    std::string name_;
    Conv2d forward_;
    bool hasInputGrad_ = true;
    std::optional<Conv2d> inputGrad_; // at unit stride
    // Strided: the product, over a plain copy of each set's weights.
    std::optional<Gemm> inputGradProduct_;
    ComputePipeline copy_;
    Tensor weightsCopy_;
    Conv2dWeightGrad weightGrad_;
};

} // namespace vkface::ops
