#version 460
// A bias's gradient: out[c] = sum over the batch and the pixels of channel c of the output's gradient.
// Bindings: 0 the gradient, NCHW (CHANNELS x PLANE per item; a fully connected layer's is PLANE = 1),
// 1 the bias gradient (CHANNELS floats). Dispatch: one workgroup per channel (x, folded into y); its lanes
// split the batch's pixels and add their sums in shared memory, in a fixed order (the result reproduces).
#include "training.h"
#include "common.glsl"

layout(local_size_x = VKFACE_WG_TRAIN) in;

VKFACE_BIAS_GRAD_CONSTANTS(VKFACE_SPEC_DECLARE) // kernels/training.h

layout(std430, binding = 0) readonly buffer Grad { float dy[]; };
layout(std430, binding = 1) writeonly buffer Out { float db[]; };
layout(push_constant) uniform Push { BiasGradParams p; };

shared float partial[VKFACE_WG_TRAIN];

void main() {
    const uint ch = linearGroup();
    if (ch >= CHANNELS) {
        return;
    }
    const uint lane = gl_LocalInvocationID.x;
    float sum = 0.0;
    for (uint i = lane; i < p.batch * PLANE; i += VKFACE_WG_TRAIN) {
        const uint n = i / PLANE;
        sum += dy[p.inOffset + n * p.inBatchStride + ch * PLANE + i % PLANE];
    }
    partial[lane] = sum;
    barrier();
    for (uint half_ = VKFACE_WG_TRAIN / 2; half_ > 0; half_ /= 2) {
        if (lane < half_) {
            partial[lane] += partial[lane + half_];
        }
        barrier();
    }
    if (lane == 0) {
        db[p.outOffset + ch] = partial[0];
    }
}
