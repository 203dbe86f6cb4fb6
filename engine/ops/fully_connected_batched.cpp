#include "engine/ops/fully_connected_batched.hpp"

#include "kernels/training.h"

#include <algorithm>
#include <fmt/format.h>

namespace vkface::ops {

namespace {

// Enough invocations for every thread of a CPU driver (a workgroup per thread at a time) and for a GPU's
// schedulers to start with, and slices long enough that the partial sums stay a small part of the traffic.
constexpr std::uint64_t kTargetInvocations = 1024;
constexpr std::uint32_t kMinSliceVec4s = 32;

std::uint64_t blocksOf(std::uint32_t batch, std::uint32_t outputs) {
    return std::uint64_t((batch + VKFACE_FC_BATCHED_ITEMS - 1) / VKFACE_FC_BATCHED_ITEMS) *
           ((outputs + VKFACE_FC_BATCHED_OUTS - 1) / VKFACE_FC_BATCHED_OUTS);
}

} // namespace

Result<FullyConnectedBatched>
FullyConnectedBatched::create(DeviceContext& device, const FullyConnectedBatchedConfig& config, std::string_view name) {
    if (config.inFeatures == 0 || config.outFeatures == 0) {
        return makeError(fmt::format("{}: a fully connected layer needs at least one input and one output", name));
    }
    FullyConnectedBatched op;
    op.config_ = config;
    op.name_ = name;
    op.rowsPerChunk_ = std::min(config.outFeatures, rowsPerBinding(device, config.inFeatures, config.maxChunkBytes));
    for (const bool reduce : {false, true}) {
        const kernels::FcBatchedConstants constants{.REDUCE = reduce, .RELU = config.relu};
        ComputePipeline& pipeline = reduce ? op.reduce_ : op.partial_;
        VKFACE_ASSIGN(
            pipeline,
            ComputePipeline::create(
                device,
                {.kernel = "fully_connected_batched",
                 .constants = constants.values(),
                 .bindings = {BindingKind::UniformTexelBuffer, BindingKind::UniformTexelBuffer,
                              BindingKind::StorageBuffer, BindingKind::StorageBuffer, BindingKind::StorageBuffer},
                 .pushBytes = sizeof(kernels::FcBatchedParams),
                 .name = fmt::format("{} ({})", name, reduce ? "slices' sum" : "fully_connected_batched")}));
    }
    op.partialFloats_ = std::uint64_t(op.slicesFor(config.maxBatch)) * config.maxBatch * op.rowsPerChunk_;
    VKFACE_ASSIGN(op.partialSums_,
                  Buffer::create(device, std::max<std::uint64_t>(op.partialFloats_, 4) * 4, kStorageUsage,
                                 MemoryUse::Device, fmt::format("{} partial sums", name)));
    VKFACE_ASSIGN(op.gemm_, Gemm::create(device, {.bias = GemmBias::PerColumn, .relu = config.relu}, name));
    return op;
}

std::uint32_t FullyConnectedBatched::slicesFor(std::uint32_t batch) const {
    if (batch == 0 || batch > config_.maxBatch) {
        return 1;
    }
    const std::uint64_t blocks = blocksOf(batch, rowsPerChunk_);
    const std::uint64_t wanted = (kTargetInvocations + blocks - 1) / blocks;
    std::uint64_t most = std::max<std::uint64_t>(config_.inFeatures / 4 / kMinSliceVec4s, 1);
    if (partialFloats_ > 0) { // a smaller batch may not take more of the partial sums than the largest
        most = std::min<std::uint64_t>(most, partialFloats_ / (std::uint64_t(batch) * rowsPerChunk_));
    }
    return static_cast<std::uint32_t>(std::clamp<std::uint64_t>(wanted, 1, std::max<std::uint64_t>(most, 1)));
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
            recorder.computeBarrier(); // the chunks' outputs interleave in y's items, and share the partial sums
        }
        if (recordDirect(recorder, x, weights.items(first, rows), flatBias.features(first, rows),
                         y.features(first, rows), rows)) {
            continue;
        }
        // C(n, o) = sum_i x[n][i] W[o][i]: B(i, o) is W read down its rows.
        gemm_.record(recorder, {.m = batch, .n = rows, .k = in},
                     {.span = x, .rowStride = x.batchStride, .colStride = 1},
                     {.span = weights.items(first, rows), .rowStride = 1, .colStride = in},
                     flatBias.features(first, rows), {.span = y.features(first, rows), .rowStride = y.batchStride});
    }
}

bool FullyConnectedBatched::recordDirect(Recorder& recorder, const TensorView& x, const TensorView& weights,
                                         const TensorView& bias, const TensorView& y, std::uint32_t rows) const {
    DeviceContext& device = recorder.device();
    const std::uint32_t in = config_.inFeatures, batch = x.shape.n;
    const std::uint64_t xFloats = std::uint64_t(batch - 1) * x.batchStride + in;
    if (in % 4 != 0 || x.offset % 4 != 0 || x.batchStride % 4 != 0 || weights.offset % 4 != 0 ||
        !texelViewFits(device, xFloats) || !texelViewFits(device, std::uint64_t(rows) * in)) {
        return false;
    }
    const BoundView tx = recorder.texelView(x, /*vec4=*/true), tw = recorder.texelView(weights, /*vec4=*/true);
    const BoundView b = bindView(device, bias), out = bindView(device, y);
    const std::uint32_t slices = slicesFor(batch);
    const std::uint32_t kVec4s = in / 4, sliceVec4s = (kVec4s + slices - 1) / slices;
    const kernels::FcBatchedParams params{.batch = batch,
                                          .outputs = rows,
                                          .k = in,
                                          .slices = slices,
                                          .sliceVec4s = sliceVec4s,
                                          .xOffset = tx.view.offset,
                                          .xStride = x.batchStride,
                                          .wOffset = tw.view.offset,
                                          .bOffset = b.view.offset,
                                          .yOffset = out.view.offset,
                                          .yStride = y.batchStride};
    const BufferBinding partials{partialSums_.handle(), 0, partialSums_.allocatedSize()};
    const BufferBinding buffers[] = {tx.binding, tw.binding, b.binding, out.binding, partials};
    const std::uint64_t outputs = std::uint64_t(batch) * rows;
    recorder.dispatch(partial_, buffers, params, groupsFor(blocksOf(batch, rows) * slices, VKFACE_FC_BATCHED_WG),
                      {name_, "fully_connected_batched", fmt::format("{}x{} -> {}x{}", batch, in, batch, rows),
                       2 * outputs * in,
                       (std::uint64_t(batch) * in + std::uint64_t(rows) * in + outputs * slices) * 4});
    if (slices > 1) {
        recorder.computeBarrier();
        recorder.dispatch(reduce_, buffers, params, groupsFor(outputs, VKFACE_FC_BATCHED_WG),
                          {name_, "fully_connected_batched sum", fmt::format("{} x {}x{}", slices, batch, rows),
                           outputs * slices, (outputs * slices + outputs + rows) * 4});
    }
    return true;
}

} // namespace vkface::ops
