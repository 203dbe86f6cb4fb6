#version 460
// The wearer's rest reference, one scale of one frame (face/rest_reference.hpp has the rule). The running
// reference is kept between frames; the neutral network reads this frame's copy of it (input), so what it read
// stays readable after the move:
//   MODE start (before the network): input = controls.restart != 0 ? frame : reference;
//   MODE move (after it): reference = input + rate * (frame - input) if logit < -threshold (called neutral),
//                         else input.
// Bindings: 0 the preprocessed frame, 1 the running reference (read by start, written by move), 2 the input the
// network reads (written by start, read by move), 3 the network's logit (move only; start binds its controls
// there), 4 controls (RestReferenceControls, set by the host). Dispatch: x over the frame's elements.
#include "rest_reference.h"
#include "common.glsl"

layout(local_size_x = VKFACE_WG_ELEMENTWISE) in;

VKFACE_REST_REFERENCE_CONSTANTS(VKFACE_SPEC_DECLARE) // kernels/rest_reference.h

layout(std430, binding = 0) readonly buffer Frame { float frame[]; };
layout(std430, binding = 1) buffer Reference { float reference[]; };
layout(std430, binding = 2) buffer NetworkInput { float netInput[]; };
layout(std430, binding = 3) readonly buffer Logit { float logit[]; };
layout(std430, binding = 4) readonly buffer Controls { RestReferenceControls controls; };
layout(push_constant) uniform Push { RestReferenceParams p; };

void main() {
    const uint i = linearGroup() * VKFACE_WG_ELEMENTWISE + gl_LocalInvocationID.x;
    if (i >= p.count) {
        return;
    }
    const float x = frame[p.frameOffset + i];
    if (MODE == VKFACE_REST_REFERENCE_START) {
        netInput[p.inputOffset + i] = controls.restart != 0u ? x : reference[p.referenceOffset + i];
        return;
    }
    const float r = netInput[p.inputOffset + i];
    reference[p.referenceOffset + i] = logit[p.logitOffset] < -controls.threshold ? r + controls.rate * (x - r) : r;
}
