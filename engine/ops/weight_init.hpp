// Initial weights for training, drawn on the host from a seed (the same seed gives the same network on every
// machine: std::mt19937 and a uniform draw written out here, not a library distribution whose algorithm the
// standard leaves open). He (Kaiming) uniform for layers followed by a ReLU, Xavier (Glorot) uniform for the
// others; biases start at zero.
#pragma once

#include <cstdint>
#include <vector>

namespace vkface::ops {

enum class WeightInit : std::uint32_t { He, Xavier };

// `count` weights of a layer with `fanIn` inputs and `fanOut` outputs per weight (a convolution's fan-in is
// inChannels * kernelH * kernelW, its fan-out outChannels * kernelH * kernelW): uniform in [-a, a] with
// a = sqrt(6 / fanIn) (He: variance 2 / fanIn) or sqrt(6 / (fanIn + fanOut)) (Xavier: 2 / (fanIn + fanOut)).
std::vector<float> initialWeights(WeightInit kind, std::size_t count, std::uint32_t fanIn, std::uint32_t fanOut,
                                  std::uint64_t seed);

} // namespace vkface::ops
