#version 460
// The fully connected layer's forward over a training batch: y[n][o] = act(sum_i x[n][i] W[o][i] + b[o]), both
// x's and W's rows read along i as vec4 texels. Each invocation owns ITEMS items x OUTS outputs over one slice of
// i and walks it a vec4 at a time: ITEMS + OUTS texels feed ITEMS x OUTS four-wide dot products in registers (no
// shared memory, no barriers). A batch of 64 makes few such blocks and a CPU driver runs each workgroup on one
// thread, so i is cut into p.slices slices: with one, the invocation adds the bias, applies the activation and
// writes y; with more, it writes its partial sums and the REDUCE pipeline (a second dispatch, after a barrier)
// adds the slices in order, then the bias and the activation.
// Bindings: 0 x, 1 W (RGBA32F uniform texel buffers), 2 b, 3 y, 4 partial sums (kernels/training.h).
// Dispatch: x over ceil(batch / ITEMS) * ceil(outputs / OUTS) * slices invocations (REDUCE: batch * outputs),
// folded into y.
#extension GL_EXT_control_flow_attributes : require
#include "training.h"
#include "common.glsl"

layout(local_size_x_id = 4) in;

VKFACE_FC_BATCHED_CONSTANTS(VKFACE_SPEC_DECLARE) // kernels/training.h

layout(binding = 0) uniform samplerBuffer xTexels;
layout(binding = 1) uniform samplerBuffer wTexels;
layout(std430, binding = 2) readonly buffer Bias { float bias[]; };
layout(std430, binding = 3) buffer Out { float y[]; };
layout(std430, binding = 4) buffer Partial { float partial[]; };
layout(push_constant) uniform Push { FcBatchedParams p; };

float activate(float v) {
    return RELU ? relu(v) : v;
}

void reduceSlices(uint i) {
    if (i >= p.batch * p.outputs) {
        return;
    }
    const uint n = i / p.outputs, o = i % p.outputs;
    float sum = 0.0;
    for (uint s = 0; s < p.slices; ++s) {
        sum += partial[(s * p.batch + n) * p.outputs + o];
    }
    y[p.yOffset + n * p.yStride + o] = activate(sum + bias[p.bOffset + o]);
}

void main() {
    const uint item = linearGroup() * WG_SIZE + gl_LocalInvocationID.x;
    if (REDUCE) {
        reduceSlices(item);
        return;
    }
    const uint outBlocks = (p.outputs + OUTS - 1) / OUTS, blocks = ((p.batch + ITEMS - 1) / ITEMS) * outBlocks;
    const uint slice = item / blocks, block = item % blocks;
    if (slice >= p.slices) {
        return;
    }
    const uint n0 = (block / outBlocks) * ITEMS, o0 = (block % outBlocks) * OUTS;
    const uint kVec4s = p.k / 4, first = slice * p.sliceVec4s, last = min(first + p.sliceVec4s, kVec4s);
    // Items and outputs past the edges are read clamped (and not written): the loop stays uniform.
    uint xRow[ITEMS], wRow[OUTS];
    [[unroll]] for (uint r = 0; r < ITEMS; ++r) {
        xRow[r] = p.xOffset / 4 + min(n0 + r, p.batch - 1) * (p.xStride / 4);
    }
    [[unroll]] for (uint c = 0; c < OUTS; ++c) {
        wRow[c] = p.wOffset / 4 + min(o0 + c, p.outputs - 1) * kVec4s;
    }
    float acc[ITEMS][OUTS];
    [[unroll]] for (uint r = 0; r < ITEMS; ++r) {
        [[unroll]] for (uint c = 0; c < OUTS; ++c) {
            acc[r][c] = 0.0;
        }
    }
    for (uint k = first; k < last; ++k) {
        vec4 xv[ITEMS], wv[OUTS];
        [[unroll]] for (uint r = 0; r < ITEMS; ++r) {
            xv[r] = texelFetch(xTexels, int(xRow[r] + k));
        }
        [[unroll]] for (uint c = 0; c < OUTS; ++c) {
            wv[c] = texelFetch(wTexels, int(wRow[c] + k));
        }
        [[unroll]] for (uint r = 0; r < ITEMS; ++r) {
            [[unroll]] for (uint c = 0; c < OUTS; ++c) {
                acc[r][c] += dot(xv[r], wv[c]);
            }
        }
    }
    for (uint r = 0; r < ITEMS; ++r) {
        for (uint c = 0; c < OUTS; ++c) {
            const uint n = n0 + r, o = o0 + c;
            if (n < p.batch && o < p.outputs) {
                if (p.slices == 1) {
                    y[p.yOffset + n * p.yStride + o] = activate(acc[r][c] + bias[p.bOffset + o]);
                } else {
                    partial[(slice * p.batch + n) * p.outputs + o] = acc[r][c];
                }
            }
        }
    }
}
