#include "engine/ops/gate.hpp"

#include "kernels/config.h"

#include <cmath>
#include <fmt/format.h>

namespace vkface::ops {

Result<Gate> Gate::create(DeviceContext& device, std::uint32_t count, std::string_view name) {
    VKFACE_CHECK(count > 0);
    Gate op;
    op.device_ = &device;
    op.count_ = count;
    op.name_ = name;
    VKFACE_ASSIGN(op.pipeline_,
                  ComputePipeline::create(device, {.kernel = "gate",
                                                   .constants = kernels::GateConstants{.COUNT = count}.values(),
                                                   // logits, expression, output, controls
                                                   .bindings = std::vector(4, BindingKind::StorageBuffer),
                                                   .pushBytes = sizeof(kernels::GateParams),
                                                   .name = fmt::format("{} (gate)", name)}));
    VKFACE_ASSIGN(op.controlBuffer_, Buffer::create(device, sizeof(kernels::GateControls), kStorageUsage,
                                                    MemoryUse::Device, fmt::format("{} alpha, beta", name)));
    VKFACE_TRY(op.setControls({}));
    return op;
}

Result<void> Gate::setControls(GateControls controls) {
    if (!std::isfinite(controls.alpha) || !std::isfinite(controls.beta)) {
        return makeError(fmt::format("the gate's alpha and beta must be finite numbers (got {} and {})", controls.alpha,
                                     controls.beta));
    }
    const kernels::GateControls values{controls.alpha, controls.beta};
    VKFACE_TRY(uploadBytes(*device_, controlBuffer_, 0, std::as_bytes(std::span(&values, 1))));
    controls_ = controls;
    return {};
}

void Gate::record(Recorder& recorder, const TensorView& logits, const TensorView& expression,
                  const TensorView& output) const {
    const std::uint32_t batch = expression.shape.n;
    VKFACE_CHECK(logits.shape.n == batch && output.shape.n == batch && logits.shape.perItem() == 1);
    VKFACE_CHECK(expression.shape.perItem() == count_ && output.shape.perItem() == count_);
    VKFACE_CHECK(logits.fitsBuffer() && expression.fitsBuffer() && output.fitsBuffer());
    const BoundView z = bindView(recorder.device(), logits), e = bindView(recorder.device(), expression),
                    out = bindView(recorder.device(), output);
    const kernels::GateParams params{
        batch,           z.view.offset,     logits.batchStride, e.view.offset, expression.batchStride,
        out.view.offset, output.batchStride};
    const BufferBinding buffers[] = {z.binding, e.binding, out.binding, bind(controlBuffer_)};
    recorder.dispatch(pipeline_, buffers, params, groupsFor(count_, VKFACE_WG_ELEMENTWISE, batch),
                      {name_, "gate", toString(expression.shape), std::uint64_t(batch) * (count_ + 4),
                       std::uint64_t(batch) * (2 * count_ + 1) * 4});
}

} // namespace vkface::ops
