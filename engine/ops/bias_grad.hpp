// A bias's gradient (kernels/bias_grad.comp): the output gradient summed over the batch and the pixels of each
// channel, for a convolution (plane = output pixels) or a fully connected layer (plane = 1).
#pragma once

#include "engine/recorder.hpp"

namespace vkface::ops {

class BiasGrad {
public:
    static Result<BiasGrad> create(DeviceContext& device, std::uint32_t channels, std::uint32_t plane,
                                   std::string_view name);
    // gradient: N x channels x plane (any shape with that many per item); out: `channels` floats.
    void record(Recorder& recorder, const TensorView& gradient, const TensorView& out) const;

private:
    std::uint32_t channels_ = 0, plane_ = 0;
    std::string name_;
    ComputePipeline pipeline_;
};

} // namespace vkface::ops
