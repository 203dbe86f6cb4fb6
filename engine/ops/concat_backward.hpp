// The gradient of a concatenation along channels is a split: each input's gradient is its slice of the
// output's gradient, read in place as a view (no kernel, no copy). The backward ops take such strided views
// wherever they take a gradient, as the forward ops write their outputs into a concatenation's slices.
#pragma once

#include "engine/tensor.hpp"

#include <span>
#include <vector>

namespace vkface::ops {

// The views of `outputGrad` (N x sum of the inputs' per-item sizes) that are the gradients of inputs of the
// given shapes (batch N each), in order.
std::vector<TensorView> concatGradients(const TensorView& outputGrad, std::span<const Shape> inputs);

} // namespace vkface::ops
