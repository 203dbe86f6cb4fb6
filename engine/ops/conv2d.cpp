#include "engine/ops/conv2d.hpp"

#include "kernels/config.h"

#include <fmt/format.h>

namespace vkface::ops {

namespace {
std::uint32_t outSize(std::uint32_t in, std::uint32_t padA, std::uint32_t padB, std::uint32_t kernel,
                      std::uint32_t dilation, std::uint32_t stride) {
    const std::int64_t span = std::int64_t(dilation) * (kernel - 1) + 1;
    const std::int64_t padded = std::int64_t(in) + padA + padB;
    return padded < span ? 0 : static_cast<std::uint32_t>((padded - span) / stride + 1);
}
} // namespace

std::uint32_t Conv2dConfig::outHeight() const {
    return outSize(inHeight, padTop, padBottom, kernelH, dilationH, strideH);
}
std::uint32_t Conv2dConfig::outWidth() const {
    return outSize(inWidth, padLeft, padRight, kernelW, dilationW, strideW);
}

Result<void> validate(const Conv2dConfig& c) {
    if (c.inChannels == 0 || c.outChannels == 0 || c.inHeight == 0 || c.inWidth == 0 || c.kernelH == 0 ||
        c.kernelW == 0 || c.strideH == 0 || c.strideW == 0 || c.dilationH == 0 || c.dilationW == 0) {
        return makeError("a convolution's channels, input size, kernel, stride and dilation must all be positive");
    }
    if (c.outHeight() == 0 || c.outWidth() == 0) {
        return makeError(fmt::format("a {}x{} kernel does not fit a {}x{} input with this padding", c.kernelH,
                                     c.kernelW, c.inHeight, c.inWidth));
    }
    if (c.poolH == 0 || c.poolW == 0 || c.resultHeight() == 0 || c.resultWidth() == 0) {
        return makeError(fmt::format("a fused {}x{} max pool does not fit the convolution's {}x{} output", c.poolH,
                                     c.poolW, c.outHeight(), c.outWidth()));
    }
    return {};
}

// Measured on lavapipe (the project's CI device) over the paper's shapes, with inputs and weights read as
// texels: a block of 4 columns times 8 channels per invocation (the 32 -> 32 layer: 1.31 ms against 1.47 for
// 8 x 4, and 1.75 for 2 x 8; 12 x 4 and 8 x 8 spill registers); a narrow output takes its whole row at once
// with 4 channels. With a fused pool, a block holds whole pool windows. The kernel's rows are unrolled where
// there are more than 4 input channels: the 32 -> 32 layer 1.39-1.43 -> 1.23-1.26 ms, where the 3 -> 32 layer
// with its pool went 0.80 -> 0.91 ms unrolled (alternating builds, 2026-12-17).
Conv2dTiling conv2dTiling(const Conv2dConfig& config, const DeviceContext&) {
    Conv2dTiling t;
    const std::uint32_t width = config.usedWidth();
    t.outputsPerRow = width <= 16 ? width : (4 + config.poolW - 1) / config.poolW * config.poolW;
    t.channelVec4s = width <= 16 ? 1 : 2;
    t.unrollRows = config.inChannels > 4;
    return t;
}

namespace {
// The smallest multiple of the subgroup size that holds a channel group's invocations, up to the default.
std::uint32_t fitWorkgroup(std::uint64_t items, const DeviceContext& device) {
    const std::uint32_t subgroup = std::max<std::uint32_t>(device.limits().subgroupSize, 1);
    std::uint64_t size = (items + subgroup - 1) / subgroup * subgroup;
    return static_cast<std::uint32_t>(std::clamp<std::uint64_t>(size, subgroup, VKFACE_WG_CONV2D));
}

// Invocations per channel group: blocks of the convolution columns that feed the result, times its rows.
std::uint64_t itemsPerGroup(const Conv2dConfig& c, const Conv2dTiling& t) {
    return std::uint64_t((c.usedWidth() + t.outputsPerRow - 1) / t.outputsPerRow) * c.resultHeight();
}
} // namespace

Result<Conv2d> Conv2d::create(DeviceContext& device, const Conv2dConfig& config, std::string_view name) {
    return create(device, config, conv2dTiling(config, device), name);
}

Result<Conv2d> Conv2d::create(DeviceContext& device, const Conv2dConfig& config, const Conv2dTiling& tiling,
                              std::string_view name) {
    if (Result<void> valid = validate(config); !valid) {
        return std::move(valid).error().context(name);
    }
    VKFACE_CHECK(tiling.outputsPerRow > 0 && tiling.channelVec4s > 0);
    VKFACE_CHECK_MSG(tiling.outputsPerRow % config.poolW == 0, "a block of columns must hold whole pool windows");
    Conv2d op;
    op.device_ = &device;
    op.config_ = config;
    op.tiling_ = tiling;
    if (op.tiling_.workgroupSize == 0) {
        op.tiling_.workgroupSize = fitWorkgroup(itemsPerGroup(config, tiling), device);
    }
    VKFACE_CHECK(op.tiling_.workgroupSize <= device.limits().maxComputeWorkGroupInvocations);
    op.tiling_.texelWeights = tiling.texelWeights && TexelView::fits(device, op.packedWeightCount() * 4);
    op.tiling_.texelInput = tiling.texelInput && texelViewFits(device, config.inputShape(1).elements());
    op.name_ = name;
    const Conv2dConfig& c = config;
    const std::vector<std::uint32_t> constants = {c.inChannels,
                                                  c.inHeight,
                                                  c.inWidth,
                                                  c.outChannels,
                                                  c.outHeight(),
                                                  c.outWidth(),
                                                  c.kernelH,
                                                  c.kernelW,
                                                  c.strideH,
                                                  c.strideW,
                                                  c.padTop,
                                                  c.padLeft,
                                                  c.dilationH,
                                                  c.dilationW,
                                                  c.relu ? 1u : 0u,
                                                  tiling.outputsPerRow,
                                                  tiling.channelVec4s,
                                                  op.tiling_.workgroupSize,
                                                  op.tiling_.texelWeights ? 1u : 0u,
                                                  op.tiling_.texelInput ? 1u : 0u,
                                                  op.rowVec4() ? 1u : 0u,
                                                  c.poolH,
                                                  c.poolW,
                                                  tiling.unrollRows ? 1u : 0u};
    VKFACE_ASSIGN(op.pipeline_, ComputePipeline::create(device, {"conv2d", constants, 6, sizeof(kernels::Conv2dParams),
                                                                 fmt::format("{} (conv2d)", name), 0, 3u << 4}));
    return op;
}

Result<void> Conv2d::upload(std::span<const float> weights, std::span<const float> bias) {
    const Conv2dConfig& c = config_;
    const std::size_t taps = std::size_t(c.inChannels) * c.kernelH * c.kernelW;
    if (weights.size() != std::size_t(c.outChannels) * taps) {
        return makeError(fmt::format("'{}': {} weights given, {} expected ({}x{}x{}x{})", name_, weights.size(),
                                     std::size_t(c.outChannels) * taps, c.outChannels, c.inChannels, c.kernelH,
                                     c.kernelW));
    }
    if (!bias.empty() && bias.size() != c.outChannels) {
        return makeError(fmt::format("'{}': {} bias values given, {} expected", name_, bias.size(), c.outChannels));
    }
    // [Cout/4][Cin][KH][KW][4]: the four output channels of a vec4 side by side, padded to whole groups.
    const std::uint32_t paddedOut = paddedOutChannels();
    std::vector<float> packed(packedWeightCount(), 0.0f);
    for (std::uint32_t o = 0; o < c.outChannels; ++o) {
        for (std::size_t t = 0; t < taps; ++t) {
            packed[((o / 4) * taps + t) * 4 + o % 4] = weights[o * taps + t];
        }
    }
    std::vector<float> paddedBias(paddedOut, 0.0f);
    std::copy(bias.begin(), bias.end(), paddedBias.begin());

    VKFACE_ASSIGN(weights_, Buffer::create(*device_, packed.size() * 4, kStorageUsage, MemoryUse::Device,
                                           fmt::format("{} weights", name_)));
    VKFACE_ASSIGN(bias_, Buffer::create(*device_, paddedBias.size() * 4, kStorageUsage, MemoryUse::Device,
                                        fmt::format("{} bias", name_)));
    // The kernel declares the texel binding whether or not it reads it, so it always gets a valid view.
    VKFACE_ASSIGN(weightTexels_,
                  TexelView::create(*device_, tiling_.texelWeights ? weights_ : bias_, VK_FORMAT_R32G32B32A32_SFLOAT,
                                    fmt::format("{} weights (texels)", name_)));
    VKFACE_TRY(uploadBytes(*device_, weights_, 0, std::as_bytes(std::span(packed))));
    return uploadBytes(*device_, bias_, 0, std::as_bytes(std::span(paddedBias)));
}

bool Conv2d::rowVec4() const {
    const Conv2dConfig& c = config_;
    return tiling_.texelInput && c.strideW == 1 && c.dilationW == 1 && c.padLeft == 0;
}

std::uint32_t Conv2d::paddedOutChannels() const {
    const std::uint32_t perGroup = 4 * tiling_.channelVec4s;
    return (config_.outChannels + perGroup - 1) / perGroup * perGroup;
}

std::size_t Conv2d::packedWeightCount() const {
    const Conv2dConfig& c = config_;
    return std::size_t(paddedOutChannels()) * c.inChannels * c.kernelH * c.kernelW;
}

std::uint64_t Conv2d::flops(std::uint32_t batch) const {
    const Conv2dConfig& c = config_;
    return 2ull * batch * c.outChannels * c.usedHeight() * c.usedWidth() * c.inChannels * c.kernelH * c.kernelW;
}

void Conv2d::record(Recorder& recorder, const TensorView& input, const TensorView& output) const {
    VKFACE_CHECK_MSG(weights_, "Conv2d::record before upload");
    const Conv2dConfig& c = config_;
    const std::uint32_t batch = input.shape.n;
    VKFACE_CHECK(input.shape == c.inputShape(batch));
    VKFACE_CHECK(output.shape == c.outputShape(batch));
    VKFACE_CHECK(input.fitsBuffer() && output.fitsBuffer());
    const std::uint32_t groups = (c.outChannels + 4 * tiling_.channelVec4s - 1) / (4 * tiling_.channelVec4s);
    const std::uint64_t items = itemsPerGroup(c, tiling_);
    const std::string shapes = toString(input.shape) + " -> " + toString(output.shape);
    // Read through a texel view, a batch is split into runs of items whose span fits one view (a few items
    // on a device with the spec's smallest texel buffers; the whole batch elsewhere): one dispatch each.
    const std::uint32_t perDispatch = tiling_.texelInput ? texelBatchRun(recorder.device(), input) : batch;
    for (std::uint32_t first = 0; first < batch; first += perDispatch) {
        const std::uint32_t n = std::min(perDispatch, batch - first);
        const TensorView inPart = input.items(first, n), outPart = output.items(first, n);
        const BoundView in = bindView(recorder.device(), inPart), out = bindView(recorder.device(), outPart);
        BoundView texels = in;
        if (tiling_.texelInput) {
            texels = recorder.texelView(inPart, rowVec4());
        } else {
            texels.binding = bind(weightTexels_); // declared by the kernel, not read
        }
        const kernels::Conv2dParams params{n, tiling_.texelInput ? texels.view.offset : in.view.offset,
                                           input.batchStride, out.view.offset, output.batchStride};
        const BufferBinding buffers[] = {in.binding,  bind(weights_),      bind(bias_),
                                         out.binding, bind(weightTexels_), texels.binding};
        const std::uint64_t bytes =
            (inPart.shape.elements() + outPart.shape.elements()) * 4 + weights_.size() + bias_.size();
        recorder.dispatch(pipeline_, buffers, params, groupsFor(items, tiling_.workgroupSize, n * groups),
                          {name_, c.pooled() ? "conv2d+maxpool" : "conv2d", shapes, flops(n), bytes});
    }
}

} // namespace vkface::ops
