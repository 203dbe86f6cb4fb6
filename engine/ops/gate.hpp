// The paper's gate (Eq. 6): out = sigmoid(alpha * (z + beta)) * e, per batch item, with z the neutral
// network's logit that the frame is expressive (not neutral) and e the expression network's weights. So the
// output goes to 0 on a neutral face and to e on an expression. The default alpha = 1, beta = 0 is the
// paper's. alpha and beta live in a small device buffer that the recorded dispatch reads, so setControls()
// changes them for the next run without re-recording.
#pragma once

#include "engine/recorder.hpp"

namespace vkface::ops {

struct GateControls {
    float alpha = 1.0f;
    float beta = 0.0f;
};

class Gate {
public:
    // `count` expression weights per batch item.
    static Result<Gate> create(DeviceContext& device, std::uint32_t count, std::string_view name);

    // Takes effect from the next submission; call it while no recorded run is executing.
    Result<void> setControls(GateControls controls);
    GateControls controls() const { return controls_; }

    // logits: N x 1; expression and output: N x count.
    void record(Recorder& recorder, const TensorView& logits, const TensorView& expression,
                const TensorView& output) const;

    std::uint32_t count() const { return count_; }

private:
    DeviceContext* device_ = nullptr;
    std::uint32_t count_ = 0;
    std::string name_;
    GateControls controls_;
    ComputePipeline pipeline_;
    Buffer controlBuffer_;
};

} // namespace vkface::ops
