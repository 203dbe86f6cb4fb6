// Naive double-precision CPU versions of the engine's kernels, written from the definitions (ONNX's operator
// semantics), independent of the kernels' layouts and blocking. Each returns values and magnitudes for
// compare() (reference.hpp).
#pragma once

#include "engine/ops/conv2d.hpp"
#include "engine/ops/maxpool2d.hpp"
#include "engine/ops/preprocess.hpp"
#include "tests/support/reference.hpp"

#include <span>

namespace vkface::testing {

Reference conv2dReference(const ops::Conv2dConfig& c, std::uint32_t batch, std::span<const float> input,
                          std::span<const float> weights, std::span<const float> bias);
Reference maxPool2dReference(const ops::MaxPool2dConfig& c, std::uint32_t batch, std::span<const float> input);
Reference fullyConnectedReference(std::uint32_t in, std::uint32_t out, bool relu, std::uint32_t batch,
                                  std::span<const float> input, std::span<const float> weights,
                                  std::span<const float> bias);
Reference preprocessReference(const ops::PreprocessConfig& c, const ops::FrameLayout& frame, const ops::Crop& crop,
                              const ops::Normalization& norm, std::span<const std::uint8_t> bytes);

} // namespace vkface::testing
