// The fully connected layer's forward for training batches: y = act(x W^T + b) over N items at once, as one
// tiled matrix product (gemm.hpp) that loads each weight once per 32 items rather than once per item. Weights
// are read where training keeps them: W as an {outFeatures, inFeatures} view (PyTorch's Linear layout), b as
// outFeatures floats. A W larger than one binding is read in chunks of whole rows (output features).
// The batch-1 inference op (fully_connected.hpp) is unchanged by this.
#pragma once

#include "engine/ops/gemm.hpp"

namespace vkface::ops {

struct FullyConnectedBatchedConfig {
    std::uint32_t inFeatures = 1;
    std::uint32_t outFeatures = 1;
    bool relu = false;
    std::uint64_t maxChunkBytes = 0; // 0: the device's maxStorageBufferRange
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

private:
    FullyConnectedBatchedConfig config_;
    std::uint32_t rowsPerChunk_ = 0;
    Gemm gemm_;
};

} // namespace vkface::ops
