#version 460
// Copies one input of a concatenation into its slice of the output, for the inputs that could not be
// written in place by their producers (graph inputs, tensors that feed more than one consumer).
// Bindings: 0 input, 1 output. Views per config.h; `count` elements per batch item.
// Dispatch: x/y fold over count, z = batch.
#include "config.h"
#include "common.glsl"

layout(local_size_x = VKFACE_WG_ELEMENTWISE) in;

layout(std430, binding = 0) readonly buffer Input { float src[]; };
layout(std430, binding = 1) writeonly buffer Output { float dst[]; };
layout(push_constant) uniform Push { ConcatParams p; };

void main() {
    const uint i = linearGroup() * VKFACE_WG_ELEMENTWISE + gl_LocalInvocationID.x;
    const uint n = gl_WorkGroupID.z;
    if (i >= p.count || n >= p.batch) {
        return;
    }
    dst[p.outOffset + n * p.outBatchStride + i] = src[p.inOffset + n * p.inBatchStride + i];
}
