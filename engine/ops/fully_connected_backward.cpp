#include "engine/ops/fully_connected_backward.hpp"

#include "kernels/training.h"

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
    op.name_ = name;
    for (const bool dx : {false, true}) {
        const kernels::FcBackwardConstants constants{.A_KCONTIG = dx};
        ComputePipeline& pipeline = dx ? op.inputGrad_ : op.weightGrad_;
        VKFACE_ASSIGN(pipeline, ComputePipeline::create(
                                    device, {.kernel = "fully_connected_backward",
                                             .constants = constants.values(),
                                             .bindings = {BindingKind::UniformTexelBuffer,
                                                          BindingKind::UniformTexelBuffer, BindingKind::StorageBuffer},
                                             .pushBytes = sizeof(kernels::FcBackwardParams),
                                             .name = fmt::format("{} {} gradient (fully_connected_backward)", name,
                                                                 dx ? "input" : "weight")}));
    }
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
        if (recordDirect(recorder, /*dx=*/false, rows, in, batch, flatDy.features(first, rows), x,
                         dWeights.items(first, rows), /*accumulate=*/false)) {
            continue;
        }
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
        if (recordDirect(recorder, /*dx=*/true, batch, in, rows, flatDy.features(first, rows),
                         weights.items(first, rows), *dx, /*accumulate=*/first > 0)) {
            continue;
        }
        (first == 0 ? product_ : accumulate_)
            .record(recorder, {.m = batch, .n = in, .k = rows},
                    {.span = flatDy.features(first, rows), .rowStride = dy.batchStride, .colStride = 1},
                    {.span = weights.items(first, rows), .rowStride = in, .colStride = 1}, std::nullopt,
                    {.span = *dx, .rowStride = dx->batchStride});
    }
}

bool FullyConnectedBackward::recordDirect(Recorder& recorder, bool dx, std::uint32_t rows, std::uint32_t cols,
                                          std::uint32_t k, const TensorView& a, const TensorView& b,
                                          const TensorView& c, bool accumulate) const {
    DeviceContext& device = recorder.device();
    auto span = [](const TensorView& v) { return std::uint64_t(v.shape.n - 1) * v.batchStride + v.shape.perItem(); };
    const bool whole = cols % 4 == 0 && k % 4 == 0 && (dx || rows % 4 == 0) && a.offset % 4 == 0 &&
                       a.batchStride % 4 == 0 && b.offset % 4 == 0 && b.batchStride % 4 == 0;
    if (!whole || !texelViewFits(device, span(a)) || !texelViewFits(device, span(b))) {
        return false;
    }
    const BoundView out = bindView(device, c);
    if (out.view.offset % 4 != 0 || c.batchStride % 4 != 0) {
        return false;
    }
    const BoundView ta = recorder.texelView(a, /*vec4=*/true), tb = recorder.texelView(b, /*vec4=*/true);
    const kernels::FcBackwardParams params{.rows = rows,
                                           .cols = cols,
                                           .k = k,
                                           .accumulate = accumulate,
                                           .aOffset = ta.view.offset,
                                           .aStride = a.batchStride,
                                           .bOffset = tb.view.offset,
                                           .bStride = b.batchStride,
                                           .cOffset = out.view.offset,
                                           .cStride = c.batchStride};
    const BufferBinding buffers[] = {ta.binding, tb.binding, out.binding};
    const std::uint64_t blocks = std::uint64_t((rows + VKFACE_FC_BACKWARD_ROWS - 1) / VKFACE_FC_BACKWARD_ROWS) *
                                 ((cols / 4 + VKFACE_FC_BACKWARD_VEC4S - 1) / VKFACE_FC_BACKWARD_VEC4S);
    const std::uint64_t outputs = std::uint64_t(rows) * cols;
    recorder.dispatch(dx ? inputGrad_ : weightGrad_, buffers, params, groupsFor(blocks, VKFACE_FC_BACKWARD_WG),
                      {fmt::format("{} {} gradient", name_, dx ? "input" : "weight"), "fully_connected_backward",
                       fmt::format("{}x{}x{}", rows, cols, k), 2 * outputs * k,
                       (std::uint64_t(rows) * k + std::uint64_t(k) * cols + outputs * (accumulate ? 2 : 1)) * 4});
    return true;
}

} // namespace vkface::ops
