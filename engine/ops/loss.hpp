// Training losses over a batch (kernels/loss.comp), value and gradient in one dispatch, as PyTorch's mean
// reductions: L2 is MSELoss (the expression networks), logistic is BCEWithLogitsLoss (the neutral network,
// whose output is a logit). The value is the mean over the batch's elements; the gradient is that mean's.
#pragma once

#include "engine/recorder.hpp"

namespace vkface::ops {

enum class LossKind : std::uint32_t { L2 = 0, Logistic = 1 };
const char* lossName(LossKind kind);

class Loss {
public:
    // `features` outputs per item.
    static Result<Loss> create(DeviceContext& device, LossKind kind, std::uint32_t features, std::string_view name);

    // prediction, target, gradient: N x features; value: one float (the mean loss).
    void record(Recorder& recorder, const TensorView& prediction, const TensorView& target, const TensorView& gradient,
                const TensorView& value) const;

    LossKind kind() const { return kind_; }

private:
    LossKind kind_ = LossKind::L2;
    std::uint32_t features_ = 0;
    std::string name_;
    ComputePipeline pipeline_;
};

} // namespace vkface::ops
