// The gradient of 2-D max pooling (kernels/maxpool2d_backward.comp): each input element gets the output
// gradient of every window whose maximum it is, the argmax recomputed from the forward's input with the
// forward's rule (MaxPool2d), so the forward stores nothing extra. Optionally fused with the gradient of a
// ReLU before the pool.
#pragma once

#include "engine/ops/maxpool2d.hpp"

namespace vkface::ops {

class MaxPool2dBackward {
public:
    // reluInput: x is a ReLU's output, and dx is to be the gradient of that ReLU's input (zero where x <= 0):
    // ActivationBackward's ReLU fused, one pass over the tensor fewer.
    // texelInput: x and dy read through texel views where they fit one (else, and without it, storage buffers).
    static Result<MaxPool2dBackward> create(DeviceContext& device, const MaxPool2dConfig& config, std::string_view name,
                                            bool reluInput = false, bool texelInput = true);
    // x: the forward's input; dy: the gradient of its output; dx: x's shape.
    void record(Recorder& recorder, const TensorView& x, const TensorView& dy, const TensorView& dx) const;
    const MaxPool2dConfig& config() const { return config_; }

private:
    MaxPool2dConfig config_;
    bool tiled_ = false; // windows that tile the input: one invocation per window (maxpool2d_backward.comp)
    bool texelInput_ = true;
    std::string name_;
    ComputePipeline storage_, texels_; // the same kernel, TEXEL_INPUT off and on
};

} // namespace vkface::ops
