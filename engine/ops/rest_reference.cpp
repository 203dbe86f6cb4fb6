#include "engine/ops/rest_reference.hpp"

#include "kernels/rest_reference.h"

#include <cmath>
#include <cstring>
#include <fmt/format.h>

namespace vkface::ops {

Result<RestReference> RestReference::create(DeviceContext& device, std::string_view name) {
    RestReference op;
    op.name_ = name;
    auto pipeline = [&](std::uint32_t mode, const char* what) {
        return ComputePipeline::create(device, {.kernel = "rest_reference",
                                                .constants = kernels::RestReferenceConstants{.MODE = mode}.values(),
                                                // frame, reference, input, logit, controls
                                                .bindings = std::vector(5, BindingKind::StorageBuffer),
                                                .pushBytes = sizeof(kernels::RestReferenceParams),
                                                .name = fmt::format("{} (rest reference, {})", name, what)});
    };
    VKFACE_ASSIGN(op.start_, pipeline(VKFACE_REST_REFERENCE_START, "start"));
    VKFACE_ASSIGN(op.move_, pipeline(VKFACE_REST_REFERENCE_MOVE, "move"));
    // Host-visible, so that the per-frame restart costs a store, not a submission of its own.
    VKFACE_ASSIGN(op.controlBuffer_, Buffer::create(device, sizeof(kernels::RestReferenceControls), kStorageUsage,
                                                    MemoryUse::Upload, fmt::format("{} controls", name)));
    VKFACE_CHECK(op.controlBuffer_.mapped() && op.controlBuffer_.hostCoherent());
    VKFACE_TRY(op.setControls({}));
    return op;
}

Result<void> RestReference::setControls(RestReferenceControls controls) {
    if (!std::isfinite(controls.rate) || controls.rate < 0.0f || controls.rate > 1.0f) {
        return makeError(fmt::format("the rest reference's rate must be a number in [0, 1] (got {})", controls.rate));
    }
    if (!std::isfinite(controls.threshold)) {
        return makeError(
            fmt::format("the rest reference's threshold must be a finite number (got {})", controls.threshold));
    }
    const kernels::RestReferenceControls values{controls.rate, controls.threshold, controls.restart ? 1u : 0u};
    std::memcpy(controlBuffer_.mapped(), &values, sizeof(values));
    controls_ = controls;
    return {};
}

void RestReference::recordStart(Recorder& recorder, const RestReferenceViews& views) const {
    // Start reads no logit: its controls stand in for the binding the kernel declares.
    record(recorder, start_, "start", bind(controlBuffer_), 0, views);
}

void RestReference::recordMove(Recorder& recorder, const TensorView& logit, const RestReferenceViews& views) const {
    VKFACE_CHECK(logit.shape.elements() == 1 && logit.fitsBuffer());
    const BoundView z = bindView(recorder.device(), logit);
    record(recorder, move_, "move", z.binding, z.view.offset, views);
}

void RestReference::record(Recorder& recorder, const ComputePipeline& pipeline, const char* mode,
                           const BufferBinding& logit, std::uint32_t logitOffset,
                           const RestReferenceViews& views) const {
    const Shape shape = views.frame.shape;
    VKFACE_CHECK(shape.n == 1 && views.reference.shape == shape && views.input.shape == shape);
    VKFACE_CHECK(views.frame.fitsBuffer() && views.reference.fitsBuffer() && views.input.fitsBuffer());
    const auto count = static_cast<std::uint32_t>(shape.perItem());
    const DeviceContext& device = recorder.device();
    const BoundView x = bindView(device, views.frame), r = bindView(device, views.reference),
                    in = bindView(device, views.input);
    const kernels::RestReferenceParams params{.count = count,
                                              .frameOffset = x.view.offset,
                                              .referenceOffset = r.view.offset,
                                              .inputOffset = in.view.offset,
                                              .logitOffset = logitOffset};
    const BufferBinding buffers[] = {x.binding, r.binding, in.binding, logit, bind(controlBuffer_)};
    recorder.dispatch(pipeline, buffers, params, groupsFor(count, VKFACE_WG_ELEMENTWISE),
                      {name_, fmt::format("rest_reference ({})", mode), toString(shape), 3ull * count, 12ull * count});
}

} // namespace vkface::ops
