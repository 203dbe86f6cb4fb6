#include "engine/ops/concat_backward.hpp"

#include "core/check.hpp"

namespace vkface::ops {

std::vector<TensorView> concatGradients(const TensorView& outputGrad, std::span<const Shape> inputs) {
    std::vector<TensorView> views;
    std::uint64_t begin = 0;
    for (const Shape& s : inputs) {
        VKFACE_CHECK(s.n == outputGrad.shape.n);
        views.push_back(outputGrad.features(static_cast<std::uint32_t>(begin), static_cast<std::uint32_t>(s.perItem()))
                            .reshaped(s));
        begin += s.perItem();
    }
    VKFACE_CHECK(begin == outputGrad.shape.perItem());
    return views;
}

} // namespace vkface::ops
