#version 460
// Read bandwidth: each invocation loads LOADS vec4s, unrolled straight-line, and stores one sum. The lanes of
// each block of LANE_BLOCK invocations (the host's choice: a subgroup) read adjacent vec4s at each load
// (coalesced), and their LOADS loads one contiguous stretch of memory, as the fully connected kernel reads its
// weights (on lavapipe 33 - 35 GB/s through texels, against 28 - 31 with the i-th load of every invocation at
// i * invocations + id, LOADS streams 8 MiB apart). The buffer holds 1.0
// everywhere, so each sum is exactly 4 * LOADS. With TEXEL the same data is fetched through a uniform texel
// buffer view instead (kernels that read weights that way are judged against that figure).
// Bindings: 0 input vec4[LOADS * invocations], 1 output, 2 the input as RGBA32F texels.
// Dispatch: invocations / 64 groups in x (and y).
#include "config.h"
#include "common.glsl"

layout(local_size_x = VKFACE_WG_ROOFLINE) in;
VKFACE_ROOFLINE_READ_CONSTANTS(VKFACE_SPEC_DECLARE) // kernels/config.h

layout(std430, binding = 0) readonly buffer Input { vec4 src[]; };
layout(std430, binding = 1) writeonly buffer Output { float dst[]; };
layout(binding = 2) uniform samplerBuffer srcTexels;
layout(push_constant) uniform Push { RooflineParams p; };

void main() {
    const uint id = linearGroup() * VKFACE_WG_ROOFLINE + gl_LocalInvocationID.x;
    if (id >= p.invocations) {
        return;
    }
    vec4 sum = vec4(0.0);
    for (uint i = 0; i < LOADS; ++i) {
        const uint index = ((id / LANE_BLOCK) * LOADS + i) * LANE_BLOCK + id % LANE_BLOCK;
        sum += TEXEL ? texelFetch(srcTexels, int(index)) : src[index];
    }
    dst[id] = sum.x + sum.y + sum.z + sum.w;
}
