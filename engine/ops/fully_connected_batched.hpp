// The fully connected layer's forward for training batches: y = act(x W^T + b) over N items at once. Where x's
// and W's rows lie in whole vec4s (inFeatures a multiple of 4, x's offset and stride too) it is
// kernels/fully_connected_batched.comp: register blocks of 8 items x 8 outputs, the inputs cut into slices so that
// a batch of 64 still gives every driver thread work, the slices' partial sums added by a second dispatch (with the
// bias and the activation). Other shapes take the tiled matrix product (gemm.hpp). Weights are read where
// training keeps them: W as an {outFeatures, inFeatures} view (PyTorch's Linear layout), b as outFeatures floats.
// A W larger than one binding is read in chunks of whole rows (output features). The batch-1 inference op
// (fully_connected.hpp) is unchanged by this.
#pragma once

#include "engine/ops/gemm.hpp"

namespace vkface::ops {

struct FullyConnectedBatchedConfig {
    std::uint32_t inFeatures = 1;
    std::uint32_t outFeatures = 1;
    bool relu = false;
    std::uint64_t maxChunkBytes = 0; // 0: the device's maxStorageBufferRange
    std::uint32_t maxBatch = 64;     // the batch the slices' partial sums are sized for (larger: one slice)
};

class FullyConnectedBatched {
public:
    static Result<FullyConnectedBatched> create(DeviceContext& device, const FullyConnectedBatchedConfig& config,
                                                std::string_view name);

    // x: N x inFeatures per item; weights: outFeatures x inFeatures; bias: outFeatures; y: N x outFeatures.
    void record(Recorder& recorder, const TensorView& x, const TensorView& weights, const TensorView& bias,
                const TensorView& y) const;

    const FullyConnectedBatchedConfig& config() const { return config_; }
    std::uint32_t rowsPerChunk() const { return rowsPerChunk_; }
    // The slices of the inputs the direct kernel cuts a batch of `batch` into (1: no partial sums).
    std::uint32_t slicesFor(std::uint32_t batch) const;

private:
    // The direct kernel, where the operands allow it; false, recording nothing, where not.
    bool recordDirect(Recorder& recorder, const TensorView& x, const TensorView& weights, const TensorView& bias,
                      const TensorView& y, std::uint32_t rows) const;

    FullyConnectedBatchedConfig config_;
    std::uint32_t rowsPerChunk_ = 0;
    std::string name_;
    ComputePipeline partial_, reduce_; // fully_connected_batched.comp
    std::uint64_t partialFloats_ = 0;  // slicesFor(maxBatch) x maxBatch x rowsPerChunk
    Buffer partialSums_;
    Gemm gemm_;
};

} // namespace vkface::ops
