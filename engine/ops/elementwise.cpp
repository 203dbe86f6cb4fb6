#include "engine/ops/elementwise.hpp"

#include <fmt/format.h>

namespace vkface::ops {

Result<Elementwise> Elementwise::create(DeviceContext& device, BinaryOp op, Broadcast broadcast, std::uint32_t perItem,
                                        std::string_view name) {
    VKFACE_CHECK(perItem > 0);
    Elementwise e;
    e.device_ = &device;
    e.op_ = op;
    e.broadcast_ = broadcast;
    e.perItem_ = perItem;
    e.name_ = name;
    const kernels::ElementwiseConstants constants{
        .COUNT = perItem, .OP = static_cast<std::uint32_t>(op), .B_MODE = static_cast<std::uint32_t>(broadcast)};
    using enum BindingKind;
    VKFACE_ASSIGN(
        e.pipeline_,
        ComputePipeline::create(device, {.kernel = "elementwise",
                                         .constants = constants.values(),
                                         .bindings = {StorageBuffer, StorageBuffer, StorageBuffer},
                                         .pushBytes = sizeof(kernels::ElementwiseParams),
                                         .name = fmt::format("{} ({})", name, op == BinaryOp::Add ? "add" : "mul")}));
    return e;
}

Result<void> Elementwise::uploadConstant(std::span<const float> values) {
    const std::size_t expected = broadcast_ == Broadcast::Scalar ? 1 : perItem_;
    if ((broadcast_ != Broadcast::Scalar && broadcast_ != Broadcast::PerItem) || values.size() != expected) {
        return makeError(fmt::format("'{}': a constant operand must be one value or one item ({} values); got {}",
                                     name_, perItem_, values.size()));
    }
    VKFACE_ASSIGN(constant_, Buffer::create(*device_, values.size() * 4, kStorageUsage, MemoryUse::Device,
                                            fmt::format("{} constant", name_)));
    return uploadBytes(*device_, constant_, 0, std::as_bytes(values));
}

void Elementwise::record(Recorder& recorder, const TensorView& a, const TensorView& out) const {
    VKFACE_CHECK_MSG(constant_, "Elementwise::record without a constant operand");
    dispatch(recorder, a, bind(constant_), 0, 0, out);
}

void Elementwise::record(Recorder& recorder, const TensorView& a, const TensorView& b, const TensorView& out) const {
    VKFACE_CHECK(b.fitsBuffer());
    switch (broadcast_) {
    case Broadcast::Same:
        VKFACE_CHECK(b.shape.n == a.shape.n && b.shape.perItem() == perItem_);
        break;
    case Broadcast::Scalar:
        VKFACE_CHECK(b.shape.elements() == 1);
        break;
    case Broadcast::PerItem:
        VKFACE_CHECK(b.shape.perItem() == perItem_);
        break;
    case Broadcast::PerBatch:
        VKFACE_CHECK(b.shape.n == a.shape.n && b.shape.perItem() == 1);
        break;
    }
    const BoundView bb = bindView(recorder.device(), b);
    dispatch(recorder, a, bb.binding, bb.view.offset, b.batchStride, out);
}

void Elementwise::dispatch(Recorder& recorder, const TensorView& a, const BufferBinding& b, std::uint32_t bOffset,
                           std::uint32_t bStride, const TensorView& out) const {
    VKFACE_CHECK(a.shape.perItem() == perItem_ && out.shape.perItem() == perItem_ && a.shape.n == out.shape.n);
    VKFACE_CHECK(a.fitsBuffer() && out.fitsBuffer());
    const BoundView ba = bindView(recorder.device(), a), bo = bindView(recorder.device(), out);
    const kernels::ElementwiseParams params{a.shape.n, ba.view.offset, a.batchStride,  bOffset,
                                            bStride,   bo.view.offset, out.batchStride};
    const BufferBinding buffers[] = {ba.binding, b, bo.binding};
    const std::uint64_t n = a.shape.elements();
    recorder.dispatch(
        pipeline_, buffers, params, groupsFor(perItem_, VKFACE_WG_ELEMENTWISE, a.shape.n),
        {name_, op_ == BinaryOp::Add ? "elementwise (add)" : "elementwise (mul)", toString(a.shape), n, n * 12});
}

} // namespace vkface::ops
