#include "engine/ops/fully_connected_backward.hpp"

#include <algorithm>
#include <fmt/format.h>

namespace vkface::ops {

Result<FullyConnectedBackward> FullyConnectedBackward::create(DeviceContext& device,
                                                              const FullyConnectedBackwardConfig& config,
                                                              std::string_view name) {
    if (config.inFeatures == 0 || config.outFeatures == 0) {
        return makeError(fmt::format("{}: a fully connected layer needs at least one input and one output", name));
    }
    FullyConnectedBackward op;
    op.config_ = config;
    op.rowsPerChunk_ = std::min(config.outFeatures, rowsPerBinding(device, config.inFeatures, config.maxChunkBytes));
    VKFACE_ASSIGN(op.product_, Gemm::create(device, {}, fmt::format("{} gradient", name)));
    VKFACE_ASSIGN(op.accumulate_, Gemm::create(device, {.accumulate = true}, fmt::format("{} input gradient", name)));
    VKFACE_ASSIGN(op.biasGrad_, BiasGrad::create(device, config.outFeatures, 1, fmt::format("{} bias gradient", name)));
    return op;
}

void FullyConnectedBackward::record(Recorder& recorder, const TensorView& x, const TensorView& dy,
                                    const TensorView& weights, const TensorView& dWeights, const TensorView& dBias,
                                    const std::optional<TensorView>& dx) const {
    const std::uint32_t in = config_.inFeatures, out = config_.outFeatures, batch = x.shape.n;
    VKFACE_CHECK(x.shape.perItem() == in && dy.shape.perItem() == out && dy.shape.n == batch);
    VKFACE_CHECK(weights.shape.n == out && weights.shape.perItem() == in && weights.batchStride == in);
    VKFACE_CHECK(dWeights.shape.n == out && dWeights.shape.perItem() == in && dWeights.batchStride == in);
    const TensorView flatDy = dy.reshaped({batch, out, 1, 1});
    for (std::uint32_t first = 0; first < out; first += rowsPerChunk_) {
        const std::uint32_t rows = std::min(rowsPerChunk_, out - first);
        // dW(o, i) = sum_n dy[n][o] x[n][i]: A is dy read down its columns.
        product_.record(recorder, {.m = rows, .n = in, .k = batch},
                        {.span = flatDy.features(first, rows), .rowStride = 1, .colStride = dy.batchStride},
                        {.span = x, .rowStride = x.batchStride, .colStride = 1}, std::nullopt,
                        {.span = dWeights.items(first, rows), .rowStride = in});
    }
    biasGrad_.record(recorder, dy, dBias);
    if (!dx) {
        return;
    }
    VKFACE_CHECK(dx->shape.perItem() == in && dx->shape.n == batch);
    for (std::uint32_t first = 0; first < out; first += rowsPerChunk_) {
        const std::uint32_t rows = std::min(rowsPerChunk_, out - first);
        if (first > 0) {
            recorder.computeBarrier(); // each chunk adds its share to all of dx
        }
        // dx(n, i) = sum_o dy[n][o] W[o][i].
        (first == 0 ? product_ : accumulate_)
            .record(recorder, {.m = batch, .n = in, .k = rows},
                    {.span = flatDy.features(first, rows), .rowStride = dy.batchStride, .colStride = 1},
                    {.span = weights.items(first, rows), .rowStride = in, .colStride = 1}, std::nullopt,
                    {.span = *dx, .rowStride = dx->batchStride});
    }
}

} // namespace vkface::ops
