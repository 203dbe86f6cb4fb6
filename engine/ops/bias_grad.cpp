#include "engine/ops/bias_grad.hpp"

#include "kernels/training.h"

#include <fmt/format.h>

namespace vkface::ops {

Result<BiasGrad> BiasGrad::create(DeviceContext& device, std::uint32_t channels, std::uint32_t plane,
                                  std::string_view name) {
    if (channels == 0 || plane == 0) {
        return makeError(fmt::format("{}: a bias gradient needs at least one channel and one pixel", name));
    }
    BiasGrad op;
    op.channels_ = channels;
    op.plane_ = plane;
    op.name_ = name;
    VKFACE_ASSIGN(op.pipeline_,
                  ComputePipeline::create(
                      device, {.kernel = "bias_grad",
                               .constants = kernels::BiasGradConstants{.CHANNELS = channels, .PLANE = plane}.values(),
                               .bindings = storageBindings(2),
                               .pushBytes = sizeof(kernels::BiasGradParams),
                               .name = fmt::format("{} (bias_grad)", name)}));
    return op;
}

void BiasGrad::record(Recorder& recorder, const TensorView& gradient, const TensorView& out) const {
    VKFACE_CHECK(gradient.shape.perItem() == std::uint64_t(channels_) * plane_);
    VKFACE_CHECK(out.shape.elements() == channels_);
    const BoundView in = bindView(recorder.device(), gradient), res = bindView(recorder.device(), out);
    const kernels::BiasGradParams params{.batch = gradient.shape.n,
                                         .inOffset = in.view.offset,
                                         .inBatchStride = gradient.batchStride,
                                         .outOffset = res.view.offset};
    const BufferBinding buffers[] = {in.binding, res.binding};
    recorder.dispatch(pipeline_, buffers, params, groupsFor(channels_, 1),
                      {name_, "bias_grad", toString(gradient.shape) + " -> " + std::to_string(channels_),
                       gradient.shape.elements(), (gradient.shape.elements() + channels_) * 4});
}

} // namespace vkface::ops
