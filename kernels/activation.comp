#version 460
// Elementwise activation, out = f(in), in place or not: ReLU, sigmoid, or a clamp to [0, 1] (ActivationKind).
// Bindings: 0 input, 1 output (float). Views per config.h; ACT_COUNT elements per batch item.
// Dispatch: one invocation per element, groupsFor(count, WG) in x/y, batch items in z.
#include "config.h"
#include "common.glsl"

layout(local_size_x = VKFACE_WG_ELEMENTWISE) in;

VKFACE_ACTIVATION_CONSTANTS(VKFACE_SPEC_DECLARE) // kernels/config.h

layout(std430, binding = 0) readonly buffer Input { float src[]; };
layout(std430, binding = 1) writeonly buffer Output { float dst[]; };
layout(push_constant) uniform Push { ActivationParams p; };

void main() {
    const uint i = linearGroup() * VKFACE_WG_ELEMENTWISE + gl_LocalInvocationID.x;
    const uint n = gl_WorkGroupID.z;
    if (i >= ACT_COUNT || n >= p.batch) {
        return;
    }
    const float x = src[p.inOffset + n * p.inBatchStride + i];
    float y;
    if (ACT_KIND == 0) {
        y = relu(x);
    } else if (ACT_KIND == 1) {
        y = 1.0 / (1.0 + exp(-x));
    } else {
        y = unitRange(x);
    }
    dst[p.outOffset + n * p.outBatchStride + i] = y;
}
