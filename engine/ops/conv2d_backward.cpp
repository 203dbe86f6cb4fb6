#include "engine/ops/conv2d_backward.hpp"

#include <fmt/format.h>

namespace vkface::ops {

Result<Conv2dBackward> Conv2dBackward::create(DeviceContext& device, const Conv2dConfig& config,
                                              std::string_view name) {
    if (Result<void> valid = validate(config); !valid) {
        return std::move(valid).error().context(name);
    }
    if (config.pooled() || config.dilationH != 1 || config.dilationW != 1 || config.weightSets != 1 ||
        config.precision != Precision::Fp32) {
        return makeError(fmt::format("{}: training takes convolutions without a fused pool or dilation, with one "
                                     "set of fp32 weights (record the pool as its own MaxPool2d)",
                                     name));
    }
    Conv2dBackward op;
    op.config_ = config;
    const Conv2dConfig& c = config;
    const ConvGeometry geometry{.inChannels = c.inChannels,
                                .inHeight = c.inHeight,
                                .inWidth = c.inWidth,
                                .outHeight = c.outHeight(),
                                .outWidth = c.outWidth(),
                                .kernelH = c.kernelH,
                                .kernelW = c.kernelW,
                                .strideH = c.strideH,
                                .strideW = c.strideW,
                                .padTop = c.padTop,
                                .padLeft = c.padLeft};
    const std::uint32_t outPlane = c.outHeight() * c.outWidth(), inPlane = c.inHeight * c.inWidth;
    // The products' rows are channels: few, so the smaller tile wastes less where there are at most 32.
    auto rowsFor = [](std::uint32_t channels) { return channels <= 32 ? 4u : 8u; };
    VKFACE_ASSIGN(op.weightGrad_, Gemm::create(device,
                                               {.a = GemmLayout::Channels,
                                                .b = GemmLayout::PatchesT,
                                                .conv = geometry,
                                                .aPlane = outPlane,
                                                .blockRows = rowsFor(c.outChannels)},
                                               fmt::format("{} weight gradient", name)));
    VKFACE_ASSIGN(op.inputGrad_, Gemm::create(device,
                                              {.a = GemmLayout::WeightsT,
                                               .b = GemmLayout::GradPatches,
                                               .c = GemmLayout::Channels,
                                               .conv = geometry,
                                               .cPlane = inPlane,
                                               .blockRows = rowsFor(c.inChannels)},
                                              fmt::format("{} input gradient", name)));
    VKFACE_ASSIGN(op.forward_, Gemm::create(device,
                                            {.b = GemmLayout::Patches,
                                             .c = GemmLayout::Channels,
                                             .bias = GemmBias::PerRow,
                                             .relu = c.relu,
                                             .conv = geometry,
                                             .cPlane = outPlane,
                                             .blockRows = rowsFor(c.outChannels)},
                                            fmt::format("{} batched forward", name)));
    VKFACE_ASSIGN(op.biasGrad_,
                  BiasGrad::create(device, c.outChannels, outPlane, fmt::format("{} bias gradient", name)));
    return op;
}

void Conv2dBackward::recordWeightGrad(Recorder& recorder, const TensorView& x, const TensorView& dy,
                                      const TensorView& dWeights, const TensorView& dBias) const {
    const Conv2dConfig& c = config_;
    const std::uint32_t batch = x.shape.n;
    VKFACE_CHECK(x.shape == c.inputShape(batch) && dy.shape == c.outputShape(batch));
    const std::uint32_t taps = c.inChannels * c.kernelH * c.kernelW;
    VKFACE_CHECK(dWeights.shape.elements() == std::uint64_t(c.outChannels) * taps);
    weightGrad_.record(recorder, {.m = c.outChannels, .n = taps, .k = batch * c.outHeight() * c.outWidth()},
                       {.span = dy, .rowStride = dy.batchStride}, {.span = x, .rowStride = x.batchStride}, std::nullopt,
                       {.span = dWeights, .rowStride = taps});
    biasGrad_.record(recorder, dy, dBias);
}

void Conv2dBackward::recordInputGrad(Recorder& recorder, const TensorView& dy, const TensorView& weights,
                                     const TensorView& dx) const {
    const Conv2dConfig& c = config_;
    const std::uint32_t batch = dy.shape.n;
    VKFACE_CHECK(dx.shape == c.inputShape(batch) && dy.shape == c.outputShape(batch));
    VKFACE_CHECK(weights.shape.elements() == std::uint64_t(c.outChannels) * c.inChannels * c.kernelH * c.kernelW);
    inputGrad_.record(
        recorder, {.m = c.inChannels, .n = batch * c.inHeight * c.inWidth, .k = c.outChannels * c.kernelH * c.kernelW},
        {.span = weights}, {.span = dy, .rowStride = dy.batchStride}, std::nullopt,
        {.span = dx, .rowStride = dx.batchStride});
}

void Conv2dBackward::recordForward(Recorder& recorder, const TensorView& x, const TensorView& weights,
                                   const TensorView& bias, const TensorView& y) const {
    const Conv2dConfig& c = config_;
    const std::uint32_t batch = x.shape.n;
    VKFACE_CHECK(x.shape == c.inputShape(batch) && y.shape == c.outputShape(batch));
    const std::uint32_t taps = c.inChannels * c.kernelH * c.kernelW;
    VKFACE_CHECK(weights.shape.elements() == std::uint64_t(c.outChannels) * taps);
    VKFACE_CHECK(bias.shape.elements() == c.outChannels);
    forward_.record(recorder, {.m = c.outChannels, .n = batch * c.outHeight() * c.outWidth(), .k = taps},
                    {.span = weights, .rowStride = taps, .colStride = 1}, {.span = x, .rowStride = x.batchStride}, bias,
                    {.span = y, .rowStride = y.batchStride});
}

} // namespace vkface::ops
