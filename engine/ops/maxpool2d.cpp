#include "engine/ops/maxpool2d.hpp"

#include "kernels/config.h"

#include <fmt/format.h>

namespace vkface::ops {

namespace {
// ONNX's rule: in ceil mode the last window must still start inside the input or its leading padding.
std::uint32_t outSize(std::uint32_t in, std::uint32_t padA, std::uint32_t padB, std::uint32_t kernel,
                      std::uint32_t dilation, std::uint32_t stride, bool ceilMode) {
    const std::int64_t span = std::int64_t(dilation) * (kernel - 1) + 1;
    const std::int64_t room = std::int64_t(in) + padA + padB - span;
    if (room < 0) {
        return 0;
    }
    std::int64_t out = (ceilMode ? (room + stride - 1) / stride : room / stride) + 1;
    if (ceilMode && (out - 1) * stride >= std::int64_t(in) + padA) {
        --out;
    }
    return static_cast<std::uint32_t>(out);
}
} // namespace

std::uint32_t MaxPool2dConfig::outHeight() const {
    return outSize(inHeight, padTop, padBottom, kernelH, dilationH, strideH, ceilMode);
}
std::uint32_t MaxPool2dConfig::outWidth() const {
    return outSize(inWidth, padLeft, padRight, kernelW, dilationW, strideW, ceilMode);
}

Result<void> validate(const MaxPool2dConfig& c) {
    if (c.channels == 0 || c.inHeight == 0 || c.inWidth == 0 || c.kernelH == 0 || c.kernelW == 0 || c.strideH == 0 ||
        c.strideW == 0 || c.dilationH == 0 || c.dilationW == 0) {
        return makeError("a max pooling's channels, input size, kernel, stride and dilation must all be positive");
    }
    if (c.padTop >= c.kernelH * c.dilationH || c.padBottom >= c.kernelH * c.dilationH ||
        c.padLeft >= c.kernelW * c.dilationW || c.padRight >= c.kernelW * c.dilationW) {
        return makeError("a max pooling's padding must be smaller than its kernel");
    }
    if (c.outHeight() == 0 || c.outWidth() == 0) {
        return makeError(fmt::format("a {}x{} pooling window does not fit a {}x{} input", c.kernelH, c.kernelW,
                                     c.inHeight, c.inWidth));
    }
    return {};
}

kernels::MaxPool2dConstants specialization(const MaxPool2dConfig& c) {
    return {.CHANNELS = c.channels,
            .H_IN = c.inHeight,
            .W_IN = c.inWidth,
            .H_OUT = c.outHeight(),
            .W_OUT = c.outWidth(),
            .K_H = c.kernelH,
            .K_W = c.kernelW,
            .STRIDE_H = c.strideH,
            .STRIDE_W = c.strideW,
            .PAD_TOP = static_cast<std::int32_t>(c.padTop),
            .PAD_LEFT = static_cast<std::int32_t>(c.padLeft),
            .DIL_H = c.dilationH,
            .DIL_W = c.dilationW};
}

Result<MaxPool2d> MaxPool2d::create(DeviceContext& device, const MaxPool2dConfig& config, std::string_view name) {
    if (Result<void> valid = validate(config); !valid) {
        return std::move(valid).error().context(name);
    }
    MaxPool2d op;
    op.config_ = config;
    op.name_ = name;
    const kernels::MaxPool2dConstants constants = specialization(config);
    VKFACE_ASSIGN(op.pipeline_,
                  ComputePipeline::create(device, {.kernel = "maxpool2d",
                                                   .constants = constants.values(),
                                                   .bindings = {BindingKind::StorageBuffer, BindingKind::StorageBuffer},
                                                   .pushBytes = sizeof(kernels::MaxPool2dParams),
                                                   .name = fmt::format("{} (maxpool2d)", name)}));
    return op;
}

void MaxPool2d::record(Recorder& recorder, const TensorView& input, const TensorView& output) const {
    const std::uint32_t batch = input.shape.n;
    VKFACE_CHECK(input.shape == config_.inputShape(batch));
    VKFACE_CHECK(output.shape == config_.outputShape(batch));
    VKFACE_CHECK(input.fitsBuffer() && output.fitsBuffer());
    const BoundView in = bindView(recorder.device(), input), out = bindView(recorder.device(), output);
    const kernels::MaxPool2dParams params{batch, in.view.offset, input.batchStride, out.view.offset,
                                          output.batchStride};
    const BufferBinding buffers[] = {in.binding, out.binding};
    const std::uint64_t outputs = output.shape.perItem();
    recorder.dispatch(pipeline_, buffers, params, groupsFor(outputs, VKFACE_WG_MAXPOOL2D, batch),
                      {name_, "maxpool2d", toString(input.shape) + " -> " + toString(output.shape),
                       output.shape.elements() * config_.kernelH * config_.kernelW,
                       (input.shape.elements() + output.shape.elements()) * 4});
}

} // namespace vkface::ops
