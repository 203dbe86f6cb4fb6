#include "engine/ops/fully_connected_batched.hpp"

#include <algorithm>
#include <fmt/format.h>

namespace vkface::ops {

Result<FullyConnectedBatched>
FullyConnectedBatched::create(DeviceContext& device, const FullyConnectedBatchedConfig& config, std::string_view name) {
    if (config.inFeatures == 0 || config.outFeatures == 0) {
        return makeError(fmt::format("{}: a fully connected layer needs at least one input and one output", name));
    }
    FullyConnectedBatched op;
    op.config_ = config;
    op.rowsPerChunk_ = std::min(config.outFeatures, rowsPerBinding(device, config.inFeatures, config.maxChunkBytes));
    VKFACE_ASSIGN(op.gemm_, Gemm::create(device, {.bias = GemmBias::PerColumn, .relu = config.relu}, name));
    return op;
}

void FullyConnectedBatched::record(Recorder& recorder, const TensorView& x, const TensorView& weights,
                                   const TensorView& bias, const TensorView& y) const {
    const std::uint32_t in = config_.inFeatures, out = config_.outFeatures, batch = x.shape.n;
    VKFACE_CHECK(x.shape.perItem() == in && y.shape.perItem() == out && y.shape.n == batch);
    VKFACE_CHECK(weights.shape.n == out && weights.shape.perItem() == in && weights.batchStride == in);
    VKFACE_CHECK(bias.shape.elements() == out);
    const TensorView flatBias = bias.reshaped({bias.shape.n, bias.shape.c * bias.shape.h * bias.shape.w, 1, 1});
    for (std::uint32_t first = 0; first < out; first += rowsPerChunk_) {
        const std::uint32_t rows = std::min(rowsPerChunk_, out - first);
        if (first > 0) {
            recorder.computeBarrier(); // the chunks' outputs interleave in y's items
        }
        // C(n, o) = sum_i x[n][i] W[o][i]: B(i, o) is W read down its rows.
        gemm_.record(recorder, {.m = batch, .n = rows, .k = in},
                     {.span = x, .rowStride = x.batchStride, .colStride = 1},
                     {.span = weights.items(first, rows), .rowStride = 1, .colStride = in},
                     flatBias.features(first, rows), {.span = y.features(first, rows), .rowStride = y.batchStride});
    }
}

} // namespace vkface::ops
