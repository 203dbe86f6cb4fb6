// The AdaGrad update (kernels/adagrad.comp), as PyTorch's torch.optim.Adagrad without weight decay:
// h += g^2, w -= lr * g / (sqrt(h) + epsilon), elementwise over a parameter tensor, its gradient and its
// accumulator (zeros at the start of training: optimizer state a checkpoint keeps). The learning rate is a
// push constant, given per record(), so a schedule sets it per step. Tensors larger than one binding (or texel
// view) are updated in chunks.
#pragma once

#include "engine/recorder.hpp"

namespace vkface::ops {

class Adagrad {
public:
    // texelInput: the three tensors read through texel views (kernels/adagrad.comp), else storage buffers only.
    static Result<Adagrad> create(DeviceContext& device, float epsilon, std::string_view name, bool texelInput = true);

    // weights, gradient, accumulator: the same element count, each contiguous.
    void record(Recorder& recorder, const TensorView& weights, const TensorView& gradient,
                const TensorView& accumulator, float learningRate) const;

    float epsilon() const { return epsilon_; }

private:
    float epsilon_ = 1e-10f;
    bool texelInput_ = true;
    std::string name_;
    ComputePipeline pipeline_;
};

// PyTorch's Adagrad default epsilon.
inline constexpr float kAdagradEpsilon = 1e-10f;

// The learning rate of step `step` of `steps` on a schedule from `first` to `last`, geometric (linear in the
// logarithm: 0.01 -> 0.0001 spends as many steps on each factor of 10). Step 0 takes `first`, the last `last`.
double learningRateAt(std::uint64_t step, std::uint64_t steps, double first, double last);

} // namespace vkface::ops
