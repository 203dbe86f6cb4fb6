#include "engine/ops/maxpool2d_backward.hpp"

#include "kernels/training.h"

#include <fmt/format.h>

namespace vkface::ops {

Result<MaxPool2dBackward> MaxPool2dBackward::create(DeviceContext& device, const MaxPool2dConfig& config,
                                                    std::string_view name, bool reluInput) {
    if (Result<void> valid = validate(config); !valid) {
        return std::move(valid).error().context(name);
    }
    MaxPool2dBackward op;
    op.config_ = config;
    op.name_ = name;
    const MaxPool2dConfig& c = config;
    op.tiled_ = c.kernelH == c.strideH && c.kernelW == c.strideW && c.padTop == 0 && c.padLeft == 0 &&
                c.padBottom == 0 && c.padRight == 0 && c.dilationH == 1 && c.dilationW == 1;
    std::vector<kernels::SpecValue> constants = specialization(config).values();
    for (const kernels::SpecValue& v :
         kernels::MaxPool2dBackwardConstants{.TILED = op.tiled_, .RELU_INPUT = reluInput}.values()) {
        constants.push_back(v);
    }
    VKFACE_ASSIGN(op.pipeline_,
                  ComputePipeline::create(device, {.kernel = "maxpool2d_backward",
                                                   .constants = constants,
                                                   .bindings = storageBindings(3),
                                                   .pushBytes = sizeof(kernels::MaxPoolBackwardParams),
                                                   .name = fmt::format("{} (maxpool2d backward)", name)}));
    return op;
}

void MaxPool2dBackward::record(Recorder& recorder, const TensorView& x, const TensorView& dy,
                               const TensorView& dx) const {
    const std::uint32_t batch = x.shape.n;
    VKFACE_CHECK(x.shape == config_.inputShape(batch) && dx.shape == x.shape);
    VKFACE_CHECK(dy.shape == config_.outputShape(batch));
    DeviceContext& device = recorder.device();
    const BoundView bx = bindView(device, x), bdy = bindView(device, dy), bdx = bindView(device, dx);
    const kernels::MaxPoolBackwardParams params{.batch = batch,
                                                .xOffset = bx.view.offset,
                                                .xBatchStride = x.batchStride,
                                                .dyOffset = bdy.view.offset,
                                                .dyBatchStride = dy.batchStride,
                                                .dxOffset = bdx.view.offset,
                                                .dxBatchStride = dx.batchStride};
    const BufferBinding buffers[] = {bx.binding, bdy.binding, bdx.binding};
    const std::uint64_t windows = std::uint64_t(config_.kernelH) * config_.kernelW;
    const MaxPool2dConfig& c = config_;
    const std::uint64_t items = tiled_ ? std::uint64_t(c.channels) * ((c.inHeight + c.strideH - 1) / c.strideH) *
                                             ((c.inWidth + c.strideW - 1) / c.strideW)
                                       : x.shape.perItem();
    recorder.dispatch(pipeline_, buffers, params, groupsFor(items, VKFACE_WG_TRAIN, batch),
                      {name_, "maxpool2d_backward", toString(dy.shape) + " -> " + toString(dx.shape),
                       x.shape.elements() * windows * windows, (2 * x.shape.elements() + dy.shape.elements()) * 4});
}

} // namespace vkface::ops
