#version 460
// Elementwise binary op, out = a + b or a * b, with b broadcast as B_MODE says (config.h VKFACE_BROADCAST_*).
// Bindings: 0 a, 1 b, 2 out (may be a itself). COUNT elements per batch item of a and out.
// Dispatch: x/y fold over COUNT, z = batch.
#include "config.h"
#include "common.glsl"

layout(local_size_x = VKFACE_WG_ELEMENTWISE) in;

VKFACE_ELEMENTWISE_CONSTANTS(VKFACE_SPEC_DECLARE) // kernels/config.h

layout(std430, binding = 0) readonly buffer A { float a[]; };
layout(std430, binding = 1) readonly buffer B { float b[]; };
layout(std430, binding = 2) writeonly buffer Output { float dst[]; };
layout(push_constant) uniform Push { ElementwiseParams p; };

void main() {
    const uint i = linearGroup() * VKFACE_WG_ELEMENTWISE + gl_LocalInvocationID.x;
    const uint n = gl_WorkGroupID.z;
    if (i >= COUNT || n >= p.batch) {
        return;
    }
    uint bi;
    if (B_MODE == VKFACE_BROADCAST_SAME) {
        bi = p.bOffset + n * p.bBatchStride + i;
    } else if (B_MODE == VKFACE_BROADCAST_SCALAR) {
        bi = p.bOffset;
    } else if (B_MODE == VKFACE_BROADCAST_PER_ITEM) {
        bi = p.bOffset + i;
    } else {
        bi = p.bOffset + n * p.bBatchStride;
    }
    const float x = a[p.aOffset + n * p.aBatchStride + i];
    const float y = b[bi];
    dst[p.outOffset + n * p.outBatchStride + i] = OP == 0 ? x + y : x * y;
}
