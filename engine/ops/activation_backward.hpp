// The gradient of ReLU or sigmoid (kernels/activation_backward.comp), from the forward's output y:
// dx = dy where y > 0 (ReLU), dx = dy y (1 - y) (sigmoid). dx may be dy's own view.
#pragma once

#include "engine/ops/activation.hpp"

namespace vkface::ops {

class ActivationBackward {
public:
    // `perItem` elements per batch item.
    static Result<ActivationBackward> create(DeviceContext& device, ActivationKind kind, std::uint32_t perItem,
                                             std::string_view name);

    void record(Recorder& recorder, const TensorView& y, const TensorView& dy, const TensorView& dx) const;

    ActivationKind kind() const { return kind_; }

private:
    ActivationKind kind_ = ActivationKind::Relu;
    std::uint32_t perItem_ = 0;
    std::string name_;
    ComputePipeline pipeline_;
};

} // namespace vkface::ops
