#include "engine/ops/conv2d_weight_grad.hpp"

#include "kernels/training.h"

#include <algorithm>
#include <fmt/format.h>

namespace vkface::ops {

namespace {
std::uint32_t ceilDiv(std::uint32_t a, std::uint32_t b) {
    return (a + b - 1) / b;
}

// Invocations of one split: channel groups x input channels x blocks of kernel rows.
std::uint32_t perSplit(const Conv2dConfig& c, const Conv2dWeightGradTiling& t) {
    return ceilDiv(c.outChannels, 4 * t.channelVec4s) * c.inChannels * ceilDiv(c.kernelH, t.kernelRows);
}
} // namespace

// Blocks of at most 3 kernel rows and 16 output columns for 8 channels: each block's fetches (8 output-gradient
// segments, 3 input segments) feed 8 x 3 x K_W x 16 multiply-adds. The batch is split until there are about
// 256 invocations, enough to keep a CPU driver's threads (and their 8-wide subgroups) busy; the second pass
// costs one read of the partial sums.
Conv2dWeightGradTiling conv2dWeightGradTiling(const Conv2dConfig& c) {
    Conv2dWeightGradTiling t;
    if (c.outChannels == 0 || c.kernelH == 0 || c.outWidth() == 0) {
        return t; // a configuration create() refuses
    }
    t.channelVec4s = std::min(2u, ceilDiv(c.outChannels, 4));
    t.kernelRows = ceilDiv(c.kernelH, ceilDiv(c.kernelH, 3));
    t.outputsPerRow = ceilDiv(c.outWidth(), ceilDiv(c.outWidth(), 16));
    t.splits = std::clamp(ceilDiv(256, std::max(perSplit(c, t), 1u)), 1u, 64u);
    return t;
}

Result<Conv2dWeightGrad> Conv2dWeightGrad::create(DeviceContext& device, const Conv2dConfig& config,
                                                  std::string_view name) {
    return create(device, config, conv2dWeightGradTiling(config), name);
}

Result<Conv2dWeightGrad> Conv2dWeightGrad::create(DeviceContext& device, const Conv2dConfig& config,
                                                  const Conv2dWeightGradTiling& tiling, std::string_view name) {
    if (Result<void> valid = validate(config); !valid) {
        return std::move(valid).error().context(name);
    }
    if (config.pooled() || config.dilationH != 1 || config.dilationW != 1) {
        return makeError(
            fmt::format("{}: the weight gradient takes convolutions without a fused pool or dilation", name));
    }
    VKFACE_CHECK(tiling.channelVec4s > 0 && tiling.kernelRows > 0 && tiling.outputsPerRow > 0 &&
                 tiling.workgroupSize > 0 && tiling.workgroupSize <= device.limits().maxComputeWorkGroupInvocations);
    Conv2dWeightGrad op;
    op.config_ = config;
    op.tiling_ = tiling;
    if (op.tiling_.splits == 0) {
        op.tiling_.splits = conv2dWeightGradTiling(config).splits;
    }
    op.tiling_.texelInput = tiling.texelInput && texelViewFits(device, config.inputShape(1).elements()) &&
                            texelViewFits(device, config.outputShape(1).elements());
    op.name_ = name;
    const Conv2dConfig& c = config;
    const std::uint64_t floats =
        (std::uint64_t(c.outChannels) * c.inChannels * c.kernelH * c.kernelW + c.outChannels) * op.tiling_.splits;
    const std::uint64_t align = std::max<std::uint64_t>(device.limits().minStorageBufferOffsetAlignment, 16) / 4;
    op.setFloats_ = (floats + align - 1) / align * align;
    VKFACE_ASSIGN(op.partial_, Buffer::create(device, op.setFloats_ * c.weightSets * 4, kStorageUsage,
                                              MemoryUse::Device, fmt::format("{} partial sums", name)));
    VKFACE_ASSIGN(op.unused_,
                  Buffer::create(device, 16, kStorageUsage, MemoryUse::Device, fmt::format("{} (not read)", name)));
    VKFACE_ASSIGN(op.unusedView_, TexelView::create(device, op.unused_, VK_FORMAT_R32G32B32A32_SFLOAT,
                                                    fmt::format("{} texels (not read)", name)));
    kernels::Conv2dWeightGradConstants constants{
        .C_IN = c.inChannels,
        .H_IN = c.inHeight,
        .W_IN = c.inWidth,
        .C_OUT = c.outChannels,
        .H_OUT = c.outHeight(),
        .W_OUT = c.outWidth(),
        .K_H = c.kernelH,
        .K_W = c.kernelW,
        .STRIDE_H = c.strideH,
        .STRIDE_W = c.strideW,
        .PAD_TOP = static_cast<std::int32_t>(c.padTop),
        .PAD_LEFT = static_cast<std::int32_t>(c.padLeft),
        .CO_VEC4 = op.tiling_.channelVec4s,
        .KH_BLOCK = op.tiling_.kernelRows,
        .OX_BLOCK = op.tiling_.outputsPerRow,
        .SPLITS = op.tiling_.splits,
        .PHASE = 0,
        .WG_SIZE = op.tiling_.workgroupSize,
        .TEXEL_INPUT = op.tiling_.texelInput,
    };
    using enum BindingKind;
    const std::vector<BindingKind> bindings = {UniformTexelBuffer, UniformTexelBuffer, StorageBuffer, StorageBuffer,
                                               StorageBuffer,      StorageBuffer,      StorageBuffer};
    VKFACE_ASSIGN(op.partials_,
                  ComputePipeline::create(device, {.kernel = "conv2d_weight_grad",
                                                   .constants = constants.values(),
                                                   .bindings = bindings,
                                                   .pushBytes = sizeof(kernels::Conv2dWeightGradParams),
                                                   .name = fmt::format("{} (conv2d_weight_grad)", name)}));
    // The sum reads none of the geometry's blocking: the smallest specialization.
    constants.PHASE = 1;
    constants.CO_VEC4 = 1;
    constants.KH_BLOCK = 1;
    constants.OX_BLOCK = 1;
    constants.TEXEL_INPUT = false;
    VKFACE_ASSIGN(op.sum_, ComputePipeline::create(device, {.kernel = "conv2d_weight_grad",
                                                            .constants = constants.values(),
                                                            .bindings = bindings,
                                                            .pushBytes = sizeof(kernels::Conv2dWeightGradParams),
                                                            .name = fmt::format("{} (conv2d_weight_grad sum)", name)}));
    return op;
}

void Conv2dWeightGrad::record(Recorder& recorder, std::uint32_t set, const TensorView& x, const TensorView& dy,
                              const TensorView& dWeights, const TensorView& dBias) const {
    const Conv2dConfig& c = config_;
    const std::uint32_t batch = x.shape.n;
    VKFACE_CHECK(set < c.weightSets);
    VKFACE_CHECK(x.shape == c.inputShape(batch) && dy.shape == c.outputShape(batch));
    VKFACE_CHECK(x.fitsBuffer() && dy.fitsBuffer());
    const std::uint64_t weights = std::uint64_t(c.outChannels) * c.inChannels * c.kernelH * c.kernelW;
    VKFACE_CHECK(dWeights.shape.elements() == weights && dBias.shape.elements() == c.outChannels);
    DeviceContext& device = recorder.device();
    const std::uint64_t used = (weights + c.outChannels) * tiling_.splits;
    const BufferBinding partial{partial_.handle(), set * setFloats_ * 4, used * 4, VK_NULL_HANDLE};
    const BufferBinding unused = bind(unusedView_);

    // Through texel views, a batch is recorded in runs of items that fit one (all of it but on devices with
    // small texel buffers), the later runs adding to the partial sums.
    std::uint32_t run = tiling_.texelInput ? std::min(texelBatchRun(device, x), texelBatchRun(device, dy)) : batch;
    if (tiling_.itemsPerDispatch > 0) {
        run = std::min(run, tiling_.itemsPerDispatch);
    }
    const std::uint32_t invocations = perSplit(c, tiling_) * tiling_.splits;
    for (std::uint32_t first = 0; first < batch; first += run) {
        if (first > 0) {
            recorder.computeBarrier(); // the run before wrote the same partial sums
        }
        const std::uint32_t n = std::min(run, batch - first);
        const TensorView xs = x.items(first, n), dys = dy.items(first, n);
        const BoundView xStore = bindView(device, xs), dyStore = bindView(device, dys);
        BoundView xTex = xStore, dyTex = dyStore;
        if (tiling_.texelInput) {
            xTex = recorder.texelView(xs, /*vec4=*/true);
            dyTex = recorder.texelView(dys, /*vec4=*/true);
        } else {
            xTex.binding = dyTex.binding = unused;
        }
        const kernels::Conv2dWeightGradParams params{.batch = n,
                                                     .itemsPerSplit = (n + tiling_.splits - 1) / tiling_.splits,
                                                     .accumulate = first > 0,
                                                     .xOffset = xTex.view.offset,
                                                     .xBatchStride = x.batchStride,
                                                     .dyOffset = dyTex.view.offset,
                                                     .dyBatchStride = dy.batchStride,
                                                     .partialOffset = 0};
        const BufferBinding buffers[] = {xTex.binding, dyTex.binding, xStore.binding, dyStore.binding,
                                         partial,      partial,       partial};
        recorder.dispatch(partials_, buffers, params, groupsFor(invocations, tiling_.workgroupSize),
                          {name_, "conv2d_weight_grad", toString(xs.shape) + ", " + toString(dys.shape),
                           2 * n * weights * c.outHeight() * c.outWidth(),
                           (xs.shape.elements() + dys.shape.elements() + used) * 4});
    }
    recorder.computeBarrier();
    const BoundView dw = bindView(device, dWeights), db = bindView(device, dBias);
    const kernels::Conv2dWeightGradParams params{
        .batch = batch, .partialOffset = 0, .dwOffset = dw.view.offset, .dbOffset = db.view.offset};
    const BufferBinding buffers[] = {unused, unused, partial, partial, partial, dw.binding, db.binding};
    recorder.dispatch(sum_, buffers, params, groupsFor(weights + c.outChannels, tiling_.workgroupSize),
                      {name_, "conv2d_weight_grad sum", fmt::format("{} x {}", tiling_.splits, weights + c.outChannels),
                       used, (used + weights + c.outChannels) * 4});
}

} // namespace vkface::ops
