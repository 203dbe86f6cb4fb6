#include "engine/ops/conv2d_backward.hpp"

#include "kernels/training.h"

#include <fmt/format.h>

namespace vkface::ops {

namespace {
// The input gradient at unit stride as a convolution of dy: dy's channels in, x's out, padded so that every
// output reads each tap that reads it in the forward (kernel - 1 - pad a side), the same size as x.
Conv2dConfig inputGradConfig(const Conv2dConfig& c) {
    return Conv2dConfig{.inChannels = c.outChannels,
                        .inHeight = c.outHeight(),
                        .inWidth = c.outWidth(),
                        .outChannels = c.inChannels,
                        .kernelH = c.kernelH,
                        .kernelW = c.kernelW,
                        .padTop = c.kernelH - 1 - c.padTop,
                        .padLeft = c.kernelW - 1 - c.padLeft,
                        .padBottom = c.kernelH - 1 - c.padBottom,
                        .padRight = c.kernelW - 1 - c.padRight,
                        .weightSets = c.weightSets};
}

bool directInputGrad(const Conv2dConfig& c) {
    return c.strideH == 1 && c.strideW == 1 && c.padTop < c.kernelH && c.padBottom < c.kernelH &&
           c.padLeft < c.kernelW && c.padRight < c.kernelW;
}
} // namespace

Result<Conv2dBackward> Conv2dBackward::create(DeviceContext& device, const Conv2dConfig& config, std::string_view name,
                                              bool inputGradient) {
    if (Result<void> valid = validate(config); !valid) {
        return std::move(valid).error().context(name);
    }
    if (config.pooled() || config.dilationH != 1 || config.dilationW != 1 || config.precision != Precision::Fp32) {
        return makeError(fmt::format("{}: training takes convolutions without a fused pool or dilation, with fp32 "
                                     "weights (record the pool as its own MaxPool2d)",
                                     name));
    }
    Conv2dBackward op;
    op.config_ = config;
    op.name_ = name;
    op.hasInputGrad_ = inputGradient;
    const Conv2dConfig& c = config;
    VKFACE_ASSIGN(op.forward_, Conv2d::create(device, c, fmt::format("{} batched forward", name)));
    VKFACE_TRY(op.forward_.allocateDeviceWeights(Conv2d::WeightSource::Oihw));
    if (inputGradient && directInputGrad(c)) {
        VKFACE_ASSIGN(op.inputGrad_,
                      Conv2d::create(device, inputGradConfig(c), fmt::format("{} input gradient", name)));
        VKFACE_TRY(op.inputGrad_->allocateDeviceWeights(Conv2d::WeightSource::InputGradient));
    } else if (inputGradient) {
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
        const std::uint32_t inPlane = c.inHeight * c.inWidth;
        // The product's rows are channels: few, so the smaller tile wastes less where there are at most 32.
        auto rowsFor = [](std::uint32_t channels) { return channels <= 32 ? 4u : 8u; };
        VKFACE_ASSIGN(op.inputGradProduct_, Gemm::create(device,
                                                         {.a = GemmLayout::WeightsT,
                                                          .b = GemmLayout::GradPatches,
                                                          .c = GemmLayout::Channels,
                                                          .conv = geometry,
                                                          .cPlane = inPlane,
                                                          .blockRows = rowsFor(c.inChannels)},
                                                         fmt::format("{} input gradient", name)));
        const std::uint32_t perSet = c.outChannels * c.inChannels * c.kernelH * c.kernelW;
        VKFACE_ASSIGN(op.weightsCopy_,
                      Tensor::create(device, {{c.weightSets, perSet, 1, 1}}, fmt::format("{} weights", name)));
        const kernels::Conv2dPackConstants copy{.C_IN = c.inChannels,
                                                .C_OUT = c.outChannels,
                                                .K_H = c.kernelH,
                                                .K_W = c.kernelW,
                                                .PADDED_OUT = 0,
                                                .LAYOUT = VKFACE_CONV2D_PACK_PLAIN};
        VKFACE_ASSIGN(op.copy_,
                      ComputePipeline::create(device, {.kernel = "conv2d_pack",
                                                       .constants = copy.values(),
                                                       .bindings = storageBindings(4),
                                                       .pushBytes = sizeof(kernels::Conv2dPackParams),
                                                       .name = fmt::format("{} weights (conv2d_pack)", name)}));
    }
    VKFACE_ASSIGN(op.weightGrad_, Conv2dWeightGrad::create(device, c, fmt::format("{} weight gradient", name)));
    return op;
}

void Conv2dBackward::recordPack(Recorder& recorder, std::span<const ConvWeights> sets) const {
    const Conv2dConfig& c = config_;
    VKFACE_CHECK(sets.size() == c.weightSets);
    for (std::uint32_t set = 0; set < c.weightSets; ++set) {
        if (set > 0) {
            recorder.computeBarrier(); // the sets' packed copies share their buffers
        }
        const ConvWeights& s = sets[set];
        forward_.recordUpload(recorder, set, s.weights, s.bias);
        if (inputGrad_) {
            inputGrad_->recordUpload(recorder, set, s.weights, std::nullopt);
        }
        if (!inputGradProduct_) {
            continue;
        }
        const TensorView to = weightsCopy_.view().items(set, 1);
        VKFACE_CHECK(s.weights.shape.elements() == to.shape.elements());
        DeviceContext& device = recorder.device();
        const BoundView from = bindView(device, s.weights), dst = bindView(device, to);
        const kernels::Conv2dPackParams params{.weightsIn = from.view.offset, .weightsOut = dst.view.offset};
        // Binding 3 (the bias, none here) is the copy again: the kernel writes nothing to it.
        const BufferBinding buffers[] = {from.binding, from.binding, dst.binding, dst.binding};
        recorder.dispatch(copy_, buffers, params, groupsFor(to.shape.elements(), VKFACE_WG_TRAIN),
                          {name_ + " weights", "conv2d_pack", toString(s.weights.shape), 0, to.shape.elements() * 8});
    }
}

void Conv2dBackward::recordForward(Recorder& recorder, std::span<const Conv2d::Instance> instances) const {
    forward_.record(recorder, instances);
}

void Conv2dBackward::recordForward(Recorder& recorder, const TensorView& x, std::uint32_t set,
                                   const TensorView& y) const {
    const Conv2d::Instance one{x, y, set};
    forward_.record(recorder, {&one, 1});
}

void Conv2dBackward::recordInputGrad(Recorder& recorder, const TensorView& dy, std::uint32_t set,
                                     const TensorView& dx) const {
    const Conv2dConfig& c = config_;
    const std::uint32_t batch = dy.shape.n;
    VKFACE_CHECK(dx.shape == c.inputShape(batch) && dy.shape == c.outputShape(batch));
    VKFACE_CHECK(set < c.weightSets);
    VKFACE_CHECK_MSG(hasInputGrad_, "Conv2dBackward::recordInputGrad on an op made without the input gradient");
    if (inputGrad_) {
        const Conv2d::Instance one{dy, dx, set};
        inputGrad_->record(recorder, {&one, 1});
        return;
    }
    inputGradProduct_->record(
        recorder, {.m = c.inChannels, .n = batch * c.inHeight * c.inWidth, .k = c.outChannels * c.kernelH * c.kernelW},
        {.span = weightsCopy_.view().items(set, 1)}, {.span = dy, .rowStride = dy.batchStride}, std::nullopt,
        {.span = dx, .rowStride = dx.batchStride});
}

void Conv2dBackward::recordWeightGrad(Recorder& recorder, const TensorView& x, const TensorView& dy, std::uint32_t set,
                                      const TensorView& dWeights, const TensorView& dBias) const {
    weightGrad_.record(recorder, set, x, dy, dWeights, dBias);
}

} // namespace vkface::ops
