#include "face/tensor_ring.hpp"

namespace vkface::face {

Result<TensorRing> TensorRing::create(DeviceContext& device, Shape item, std::uint32_t slots, std::string_view name) {
    VKFACE_CHECK(item.n == 1 && slots > 0);
    TensorRing ring;
    ring.item_ = item;
    ring.slots_ = slots;
    VKFACE_ASSIGN(ring.storage_, Tensor::create(device, {{slots, item.c, item.h, item.w}}, name));
    return ring;
}

TensorView TensorRing::slot(std::uint64_t frame) const {
    TensorView v = storage_.view();
    v.offset = static_cast<std::uint32_t>((frame % slots_) * item_.perItem());
    v.shape = item_;
    return v;
}

} // namespace vkface::face
