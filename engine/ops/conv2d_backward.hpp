// A convolution's gradients for a training batch (one weight set, no dilation, no fused pool; a fused ReLU's
// gradient is ActivationBackward's, applied first), each an im2col matrix product whose patches the kernel
// gathers on the fly (gemm.hpp), never stored:
//   dW[co][ci][kh][kw] = sum over n, oy, ox of dy[n][co][oy][ox] x[n][ci][oy*s + kh - pad][ox*s + kw - pad]
//   db[co]             = sum over n, oy, ox of dy[n][co][oy][ox]
//   dx[n][ci][y][x]    = sum over co, kh, kw of W[co][ci][kh][kw] dy[n][co][oy][ox], where (y, x) is read by
//                        output (oy, ox) through tap (kh, kw)
// Weights and their gradient are OIHW, as the forward op takes them. The forward for training is the
// existing Conv2d, or recordForward here (the same product the other way round, for batches).
#pragma once

#include "engine/ops/bias_grad.hpp"
#include "engine/ops/conv2d.hpp"
#include "engine/ops/gemm.hpp"

#include <optional>

namespace vkface::ops {

class Conv2dBackward {
public:
    static Result<Conv2dBackward> create(DeviceContext& device, const Conv2dConfig& config, std::string_view name);

    // x: the forward's input; dy: the gradient of the convolution's output (config.outputShape without a
    // pool); writes dWeights (OIHW) and dBias (outChannels floats).
    void recordWeightGrad(Recorder& recorder, const TensorView& x, const TensorView& dy, const TensorView& dWeights,
                          const TensorView& dBias) const;
    // Writes dx (the input's shape) from dy and the weights (OIHW).
    void recordInputGrad(Recorder& recorder, const TensorView& dy, const TensorView& weights,
                         const TensorView& dx) const;
    // y = conv(x, W) + b (ReLU'd where config.relu), the batched forward as one matrix product.
    void recordForward(Recorder& recorder, const TensorView& x, const TensorView& weights, const TensorView& bias,
                       const TensorView& y) const;

    const Conv2dConfig& config() const { return config_; }

private:
    Conv2dConfig config_;
    Gemm weightGrad_, inputGrad_, forward_;
    BiasGrad biasGrad_;
};

} // namespace vkface::ops
