#include "engine/ops/maxpool2d_backward.hpp"

#include "kernels/training.h"

#include <fmt/format.h>

namespace vkface::ops {

Result<MaxPool2dBackward> MaxPool2dBackward::create(DeviceContext& device, const MaxPool2dConfig& config,
                                                    std::string_view name, bool reluInput, bool texelInput) {
    if (Result<void> valid = validate(config); !valid) {
        return std::move(valid).error().context(name);
    }
    MaxPool2dBackward op;
    op.config_ = config;
    op.name_ = name;
    op.texelInput_ = texelInput;
    const MaxPool2dConfig& c = config;
    op.tiled_ = c.kernelH == c.strideH && c.kernelW == c.strideW && c.padTop == 0 && c.padLeft == 0 &&
                c.padBottom == 0 && c.padRight == 0 && c.dilationH == 1 && c.dilationW == 1;
    for (const bool texels : {false, true}) {
        std::vector<kernels::SpecValue> constants = specialization(config).values();
        for (const kernels::SpecValue& v :
             kernels::MaxPool2dBackwardConstants{.TILED = op.tiled_, .RELU_INPUT = reluInput, .TEXEL_INPUT = texels}
                 .values()) {
            constants.push_back(v);
        }
        using enum BindingKind;
        ComputePipeline& pipeline = texels ? op.texels_ : op.storage_;
        VKFACE_ASSIGN(pipeline,
                      ComputePipeline::create(device, {.kernel = "maxpool2d_backward",
                                                       .constants = constants,
                                                       .bindings = {StorageBuffer, StorageBuffer, StorageBuffer,
                                                                    UniformTexelBuffer, UniformTexelBuffer},
                                                       .pushBytes = sizeof(kernels::MaxPoolBackwardParams),
                                                       .name = fmt::format("{} (maxpool2d backward{})", name,
                                                                           texels ? ", texel input" : "")}));
    }
    return op;
}

void MaxPool2dBackward::record(Recorder& recorder, const TensorView& x, const TensorView& dy,
                               const TensorView& dx) const {
    const std::uint32_t batch = x.shape.n;
    VKFACE_CHECK(x.shape == config_.inputShape(batch) && dx.shape == x.shape);
    VKFACE_CHECK(dy.shape == config_.outputShape(batch));
    DeviceContext& device = recorder.device();
    auto floats = [](const TensorView& v) { return std::uint64_t(v.shape.n - 1) * v.batchStride + v.shape.perItem(); };
    const bool texels = texelInput_ && texelViewFits(device, floats(x)) && texelViewFits(device, floats(dy));
    const BoundView bx = bindView(device, x), bdy = bindView(device, dy), bdx = bindView(device, dx);
    // Without texel input the texel bindings still need views: one float of each tensor, never read.
    auto first = [](TensorView v) {
        v.shape = Shape{1, 1, 1, 1};
        v.batchStride = 1;
        return v;
    };
    const BoundView tx = recorder.texelView(texels ? x : first(x)), tdy = recorder.texelView(texels ? dy : first(dy));
    const kernels::MaxPoolBackwardParams params{.batch = batch,
                                                .xOffset = texels ? tx.view.offset : bx.view.offset,
                                                .xBatchStride = x.batchStride,
                                                .dyOffset = texels ? tdy.view.offset : bdy.view.offset,
                                                .dyBatchStride = dy.batchStride,
                                                .dxOffset = bdx.view.offset,
                                                .dxBatchStride = dx.batchStride};
    const BufferBinding buffers[] = {bx.binding, bdy.binding, bdx.binding, tx.binding, tdy.binding};
    const std::uint64_t windows = std::uint64_t(config_.kernelH) * config_.kernelW;
    const MaxPool2dConfig& c = config_;
    const std::uint64_t items = tiled_ ? std::uint64_t(c.channels) * ((c.inHeight + c.strideH - 1) / c.strideH) *
                                             ((c.inWidth + c.strideW - 1) / c.strideW)
                                       : x.shape.perItem();
    recorder.dispatch(texels ? texels_ : storage_, buffers, params, groupsFor(items, VKFACE_WG_TRAIN, batch),
                      {name_, "maxpool2d_backward", toString(dy.shape) + " -> " + toString(dx.shape),
                       x.shape.elements() * windows * windows, (2 * x.shape.elements() + dy.shape.elements()) * 4});
}

} // namespace vkface::ops
