// A ring of the last `slots` values of a per-frame tensor, on the device: frame t lives in slot t mod slots,
// so the network reads I^t and I^(t-k) from two slots and nothing is uploaded or preprocessed twice.
#pragma once

#include "engine/tensor.hpp"

namespace vkface::face {

class TensorRing {
public:
    // `item` is one slot's shape with n = 1.
    static Result<TensorRing> create(DeviceContext& device, Shape item, std::uint32_t slots, std::string_view name);

    std::uint32_t slots() const { return slots_; }
    // The slot of frame `frame` (any frame number; wraps).
    TensorView slot(std::uint64_t frame) const;
    const Tensor& storage() const { return storage_; }

private:
    Shape item_;
    std::uint32_t slots_ = 0;
    Tensor storage_;
};

} // namespace vkface::face
