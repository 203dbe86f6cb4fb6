#include "engine/ops/activation_backward.hpp"

#include "kernels/training.h"

#include <fmt/format.h>

namespace vkface::ops {

Result<ActivationBackward> ActivationBackward::create(DeviceContext& device, ActivationKind kind, std::uint32_t perItem,
                                                      std::string_view name) {
    if (perItem == 0) {
        return makeError(fmt::format("{}: an activation's gradient needs at least one element per item", name));
    }
    if (kind == ActivationKind::UnitRange) {
        return makeError(
            fmt::format("{}: the clamp to [0, 1] has no gradient op (it is applied after inference only)", name));
    }
    ActivationBackward op;
    op.kind_ = kind;
    op.perItem_ = perItem;
    op.name_ = name;
    VKFACE_ASSIGN(op.pipeline_, ComputePipeline::create(
                                    device, {.kernel = "activation_backward",
                                             .constants =
                                                 kernels::ActivationBackwardConstants{
                                                     .COUNT = perItem, .KIND = static_cast<std::uint32_t>(kind)}
                                                     .values(),
                                             .bindings = storageBindings(3),
                                             .pushBytes = sizeof(kernels::ActivationBackwardParams),
                                             .name = fmt::format("{} ({} backward)", name, activationName(kind))}));
    return op;
}

void ActivationBackward::record(Recorder& recorder, const TensorView& y, const TensorView& dy,
                                const TensorView& dx) const {
    const std::uint32_t batch = y.shape.n;
    VKFACE_CHECK(y.shape.perItem() == perItem_ && dy.shape.perItem() == perItem_ && dx.shape.perItem() == perItem_);
    VKFACE_CHECK(dy.shape.n == batch && dx.shape.n == batch);
    DeviceContext& device = recorder.device();
    const BoundView by = bindView(device, y), bdy = bindView(device, dy), bdx = bindView(device, dx);
    const kernels::ActivationBackwardParams params{.batch = batch,
                                                   .yOffset = by.view.offset,
                                                   .yBatchStride = y.batchStride,
                                                   .dyOffset = bdy.view.offset,
                                                   .dyBatchStride = dy.batchStride,
                                                   .dxOffset = bdx.view.offset,
                                                   .dxBatchStride = dx.batchStride};
    const BufferBinding buffers[] = {by.binding, bdy.binding, bdx.binding};
    const std::uint64_t elements = y.shape.elements();
    recorder.dispatch(pipeline_, buffers, params, groupsFor(perItem_, VKFACE_WG_TRAIN, batch),
                      {name_, "activation_backward", toString(y.shape),
                       elements * (kind_ == ActivationKind::Relu ? 1 : 3), elements * 12});
}

} // namespace vkface::ops
