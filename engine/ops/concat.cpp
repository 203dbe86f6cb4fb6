#include "engine/ops/concat.hpp"

#include "kernels/config.h"

#include <fmt/format.h>

namespace vkface::ops {

std::vector<TensorView> concatSlices(const TensorView& output, std::span<const Shape> inputShapes) {
    std::vector<TensorView> slices;
    std::uint64_t begin = 0;
    for (const Shape& s : inputShapes) {
        VKFACE_CHECK(s.n == output.shape.n);
        TensorView v = output.features(static_cast<std::uint32_t>(begin), static_cast<std::uint32_t>(s.perItem()));
        slices.push_back(v.reshaped(s));
        begin += s.perItem();
    }
    VKFACE_CHECK(begin == output.shape.perItem());
    return slices;
}

Result<Concat> Concat::create(DeviceContext& device, std::string_view name) {
    Concat op;
    op.name_ = name;
    VKFACE_ASSIGN(op.pipeline_,
                  ComputePipeline::create(device, {.kernel = "concat",
                                                   .bindings = {BindingKind::StorageBuffer, BindingKind::StorageBuffer},
                                                   .pushBytes = sizeof(kernels::ConcatParams),
                                                   .name = fmt::format("{} (concat)", name)}));
    return op;
}

void Concat::record(Recorder& recorder, const TensorView& input, const TensorView& slice) const {
    VKFACE_CHECK(input.shape == slice.shape && input.fitsBuffer() && slice.fitsBuffer());
    const std::uint32_t count = static_cast<std::uint32_t>(input.shape.perItem());
    const BoundView in = bindView(recorder.device(), input), out = bindView(recorder.device(), slice);
    const kernels::ConcatParams params{input.shape.n,     count,           in.view.offset,
                                       input.batchStride, out.view.offset, slice.batchStride};
    const BufferBinding buffers[] = {in.binding, out.binding};
    recorder.dispatch(pipeline_, buffers, params, groupsFor(count, VKFACE_WG_ELEMENTWISE, input.shape.n),
                      {name_, "concat", toString(input.shape), 0, input.shape.elements() * 8});
}

} // namespace vkface::ops
