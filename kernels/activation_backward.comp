#version 460
// Gradient of ReLU or sigmoid from the forward's output y: dx = dy * (y > 0), or dx = dy * y * (1 - y).
// dx may be dy's own view (in place).
// Bindings: 0 y, 1 dy, 2 dx (float views). Dispatch: one invocation per element, groupsFor(COUNT, WG) in
// x/y, batch items in z.
#include "training.h"
#include "common.glsl"

layout(local_size_x = VKFACE_WG_TRAIN) in;

VKFACE_ACTIVATION_BACKWARD_CONSTANTS(VKFACE_SPEC_DECLARE) // kernels/training.h

layout(std430, binding = 0) readonly buffer Forward { float y[]; };
layout(std430, binding = 1) readonly buffer GradOut { float dy[]; };
layout(std430, binding = 2) writeonly buffer GradIn { float dx[]; };
layout(push_constant) uniform Push { ActivationBackwardParams p; };

void main() {
    const uint i = linearGroup() * VKFACE_WG_TRAIN + gl_LocalInvocationID.x;
    const uint n = gl_WorkGroupID.z;
    if (i >= COUNT || n >= p.batch) {
        return;
    }
    const float fwd = y[p.yOffset + n * p.yBatchStride + i];
    const float g = dy[p.dyOffset + n * p.dyBatchStride + i];
    float r;
    if (KIND == 0) {
        r = fwd > 0.0 ? g : 0.0;
    } else {
        r = g * fwd * (1.0 - fwd);
    }
    dx[p.dxOffset + n * p.dxBatchStride + i] = r;
}
