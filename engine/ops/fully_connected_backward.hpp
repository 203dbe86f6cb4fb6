// The fully connected layer's gradients for a training batch, y = x W^T + b (before any activation: apply
// ActivationBackward first): dW = dy^T x, db = the sum of dy over the batch, dx = dy W. dW and dx are products
// of kernels/fully_connected_backward.comp (register blocks, texel reads) where every operand lies in whole
// vec4s, and of the tiled matrix product (gemm.hpp) otherwise; db is a reduction (bias_grad.hpp). Weights and their
// gradients are {outFeatures, inFeatures} views (PyTorch's Linear layout); a W larger than one binding is handled in
// chunks of whole rows, dx adding up the chunks' contributions.
#pragma once

#include "engine/ops/bias_grad.hpp"
#include "engine/ops/gemm.hpp"

#include <optional>

namespace vkface::ops {

struct FullyConnectedBackwardConfig {
    std::uint32_t inFeatures = 1;
    std::uint32_t outFeatures = 1;
    std::uint64_t maxChunkBytes = 0; // 0: the device's maxStorageBufferRange
};

class FullyConnectedBackward {
public:
    static Result<FullyConnectedBackward> create(DeviceContext& device, const FullyConnectedBackwardConfig& config,
                                                 std::string_view name);

    // x: the forward's input, N x inFeatures; dy: N x outFeatures; weights: the forward's W. Writes dWeights
    // (outFeatures x inFeatures) and dBias (outFeatures), and dx (N x inFeatures) where given (the first layer
    // needs none). dx may be a slice of a wider tensor (a concatenation's gradient).
    void record(Recorder& recorder, const TensorView& x, const TensorView& dy, const TensorView& weights,
                const TensorView& dWeights, const TensorView& dBias, const std::optional<TensorView>& dx) const;

    const FullyConnectedBackwardConfig& config() const { return config_; }
    std::uint32_t rowsPerChunk() const { return rowsPerChunk_; }

private:
    FullyConnectedBackwardConfig config_;
    std::uint32_t rowsPerChunk_ = 0;
    // The direct kernel's product, where the operands allow it (whole vec4s, texel views that fit); false,
    // recording nothing, where not. a: A's view (its items' stride is aStride); b, c likewise.
    bool recordDirect(Recorder& recorder, bool dx, std::uint32_t rows, std::uint32_t cols, std::uint32_t k,
                      const TensorView& a, const TensorView& b, const TensorView& c, bool accumulate) const;

    std::string name_;
    ComputePipeline weightGrad_, inputGrad_; // fully_connected_backward.comp
    Gemm product_;                           // dW and the first chunk of dx
    Gemm accumulate_;                        // the later chunks of dx
    BiasGrad biasGrad_;
};

} // namespace vkface::ops
