// The device's part of the wearer's rest reference (face/rest_reference.hpp has the rule and its host version):
// per input scale, a running mean of the preprocessed mouth frames that the neutral network called neutral.
// Two dispatches of one kernel around the neutral network, on three tensors of one scale (one batch item each):
// the frame, the running reference (kept from frame to frame) and the network's input (this frame's reference,
// which the network reads and which stays readable after the move):
//   recordStart, before the network: input = frame if this frame restarts the reference, else reference;
//   recordMove, after it: reference = input, moved toward the frame by `rate` if the logit < -threshold.
// The rate, the threshold and this frame's restart live in a small host-visible buffer that the recorded
// dispatches read, so setControls() changes them for the next submission without re-recording.
#pragma once

#include "engine/recorder.hpp"

namespace vkface::ops {

struct RestReferenceControls {
    float rate = 0.02f;     // in [0, 1]
    float threshold = 0.0f; // called neutral: logit < -threshold
    bool restart = true;    // the next recordStart takes the frame as the reference
};

// One scale's tensors, each one batch item of the same shape.
struct RestReferenceViews {
    TensorView frame;     // the preprocessed frame
    TensorView reference; // the running reference
    TensorView input;     // what the neutral network reads this frame
};

class RestReference {
public:
    static Result<RestReference> create(DeviceContext& device, std::string_view name);

    // Written to host-visible memory at once: call it while no submission that reads it is executing.
    Result<void> setControls(RestReferenceControls controls);
    RestReferenceControls controls() const { return controls_; }

    // A barrier must separate start from the frame's writer and from the network that reads the input, and
    // move from the network that writes the logit; logit: one element, that the frame is expressive.
    void recordStart(Recorder& recorder, const RestReferenceViews& views) const;
    void recordMove(Recorder& recorder, const TensorView& logit, const RestReferenceViews& views) const;

    std::uint64_t controlBytes() const { return controlBuffer_.size(); }

private:
    void record(Recorder& recorder, const ComputePipeline& pipeline, const char* mode, const BufferBinding& logit,
                std::uint32_t logitOffset, const RestReferenceViews& views) const;

    std::string name_;
    RestReferenceControls controls_;
    ComputePipeline start_, move_;
    Buffer controlBuffer_; // kernels::RestReferenceControls, host-visible and coherent
};

} // namespace vkface::ops
