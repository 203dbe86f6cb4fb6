#include "engine/ops/loss.hpp"

#include "kernels/training.h"

#include <fmt/format.h>

namespace vkface::ops {

const char* lossName(LossKind kind) {
    return kind == LossKind::L2 ? "l2" : "logistic";
}

Result<Loss> Loss::create(DeviceContext& device, LossKind kind, std::uint32_t features, std::string_view name) {
    if (features == 0) {
        return makeError(fmt::format("{}: a loss needs at least one output per item", name));
    }
    Loss op;
    op.kind_ = kind;
    op.features_ = features;
    op.name_ = name;
    VKFACE_ASSIGN(
        op.pipeline_,
        ComputePipeline::create(
            device,
            {.kernel = "loss",
             .constants =
                 kernels::LossConstants{.FEATURES = features, .KIND = static_cast<std::uint32_t>(kind)}.values(),
             .bindings = storageBindings(4),
             .pushBytes = sizeof(kernels::LossParams),
             .name = fmt::format("{} ({} loss)", name, lossName(kind))}));
    return op;
}

void Loss::record(Recorder& recorder, const TensorView& prediction, const TensorView& target,
                  const TensorView& gradient, const TensorView& value) const {
    const std::uint32_t batch = prediction.shape.n;
    VKFACE_CHECK(prediction.shape.perItem() == features_ && target.shape.perItem() == features_ &&
                 gradient.shape.perItem() == features_);
    VKFACE_CHECK(target.shape.n == batch && gradient.shape.n == batch && value.shape.elements() == 1);
    DeviceContext& device = recorder.device();
    const BoundView bp = bindView(device, prediction), bt = bindView(device, target), bg = bindView(device, gradient),
                    bv = bindView(device, value);
    const kernels::LossParams params{.batch = batch,
                                     .pOffset = bp.view.offset,
                                     .pBatchStride = prediction.batchStride,
                                     .tOffset = bt.view.offset,
                                     .tBatchStride = target.batchStride,
                                     .gOffset = bg.view.offset,
                                     .gBatchStride = gradient.batchStride,
                                     .lossOffset = bv.view.offset};
    const BufferBinding buffers[] = {bp.binding, bt.binding, bg.binding, bv.binding};
    const std::uint64_t elements = prediction.shape.elements();
    recorder.dispatch(
        pipeline_, buffers, params, Groups{},
        {name_, "loss", toString(prediction.shape), elements * (kind_ == LossKind::L2 ? 4 : 12), elements * 12 + 4});
}

} // namespace vkface::ops
