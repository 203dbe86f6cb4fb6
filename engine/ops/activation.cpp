#include "engine/ops/activation.hpp"

#include "kernels/config.h"

#include <fmt/format.h>

namespace vkface::ops {

const char* activationName(ActivationKind kind) {
    switch (kind) {
    case ActivationKind::Relu:
        return "relu";
    case ActivationKind::Sigmoid:
        return "sigmoid";
    case ActivationKind::UnitRange:
        return "unit-range";
    }
    return "?";
}

Result<Activation> Activation::create(DeviceContext& device, ActivationKind kind, std::uint32_t perItem,
                                      std::string_view name) {
    VKFACE_CHECK(perItem > 0);
    Activation op;
    op.kind_ = kind;
    op.perItem_ = perItem;
    op.name_ = name;
    const kernels::ActivationConstants constants{.ACT_COUNT = perItem, .ACT_KIND = static_cast<std::uint32_t>(kind)};
    VKFACE_ASSIGN(op.pipeline_,
                  ComputePipeline::create(device, {.kernel = "activation",
                                                   .constants = constants.values(),
                                                   .bindings = {BindingKind::StorageBuffer, BindingKind::StorageBuffer},
                                                   .pushBytes = sizeof(kernels::ActivationParams),
                                                   .name = fmt::format("{} ({})", name, activationName(kind))}));
    return op;
}

void Activation::record(Recorder& recorder, const TensorView& input, const TensorView& output) const {
    VKFACE_CHECK(input.shape.perItem() == perItem_ && output.shape.perItem() == perItem_);
    VKFACE_CHECK(input.shape.n == output.shape.n && input.fitsBuffer() && output.fitsBuffer());
    const BoundView in = bindView(recorder.device(), input), out = bindView(recorder.device(), output);
    const kernels::ActivationParams params{input.shape.n, in.view.offset, input.batchStride, out.view.offset,
                                           output.batchStride};
    const BufferBinding buffers[] = {in.binding, out.binding};
    const std::uint64_t elements = input.shape.elements();
    const std::uint64_t flops = elements * (kind_ == ActivationKind::Sigmoid ? 4
                                            : kind_ == ActivationKind::Relu  ? 1
                                                                             : 2);
    recorder.dispatch(pipeline_, buffers, params, groupsFor(perItem_, VKFACE_WG_ELEMENTWISE, input.shape.n),
                      {name_, "activation", toString(input.shape), flops, elements * 8});
}

} // namespace vkface::ops
