#version 460
// The paper's gate (Eq. 6): out[n][i] = sigmoid(alpha * (z[n] + beta)) * clamp(e[n][i], 0, 1), with z the neutral
// network's logit of "this frame is expressive" and e the expression network's weights, clamped to the rig's
// range [0, 1] (Eq. 1: a regression's raw outputs stray outside it), so the gated weights are in [0, 1] too. alpha and beta are
// read from a buffer, so they change between runs without re-recording.
// Bindings: 0 logits (one per batch item), 1 expression weights, 2 output, 3 controls (GateControls).
// Dispatch: x over COUNT, z = batch.
#include "config.h"
#include "common.glsl"

layout(local_size_x = VKFACE_WG_ELEMENTWISE) in;

VKFACE_GATE_CONSTANTS(VKFACE_SPEC_DECLARE) // kernels/config.h

layout(std430, binding = 0) readonly buffer Logits { float logits[]; };
layout(std430, binding = 1) readonly buffer Expression { float expression[]; };
layout(std430, binding = 2) writeonly buffer Output { float dst[]; };
layout(std430, binding = 3) readonly buffer Controls { GateControls controls; };
layout(push_constant) uniform Push { GateParams p; };

void main() {
    const uint i = linearGroup() * VKFACE_WG_ELEMENTWISE + gl_LocalInvocationID.x;
    const uint n = gl_WorkGroupID.z;
    if (i >= COUNT || n >= p.batch) {
        return;
    }
    const float z = logits[p.logitOffset + n * p.logitBatchStride];
    const float gate = 1.0 / (1.0 + exp(-controls.alpha * (z + controls.beta)));
    dst[p.outOffset + n * p.outBatchStride + i] = gate * unitRange(expression[p.inOffset + n * p.inBatchStride + i]);
}
