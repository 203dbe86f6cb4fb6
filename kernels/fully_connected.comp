#version 460
// Fully connected layer, y[n][o] = act(sum_k W[o][k] x[n][k] + b[o]), for one chunk of the output features
// (a weight matrix larger than one storage-buffer binding is split by output features; see the host op).
// Bindings: 0 input (N x K views), 1 weights of this chunk packed K-major as [K][O/4] vec4 (f16vec4 when
// built as fully_connected_f16), zero-padded to whole OUT_VEC4 groups; 2 bias (all features); 3 output;
// 4 scratch for split-K partial sums, [K_SPLIT][batch][all features].
// Adjacent invocations read adjacent weight vec4s of the same k, so loads are contiguous across lanes; each
// invocation keeps OUT_VEC4 x BATCH_TILE accumulators, so a weight loaded once serves BATCH_TILE inputs.
// PHASE 0: invocation (output group, k slice, batch tile) sums its k slice; with K_SPLIT = 1 it finishes the
// output, else it writes a partial sum. PHASE 1 (K_SPLIT > 1): adds the partial sums, bias and activation.
// Dispatch, phase 0: x = output groups / WG, y = K_SPLIT, z = batch tiles; phase 1: x/y fold over features, z = batch.
#include "config.h"
#include "common.glsl"

#ifdef VKFACE_F16
#extension GL_EXT_shader_16bit_storage : require
#extension GL_EXT_shader_explicit_arithmetic_types_float16 : require
#define WEIGHT_VEC f16vec4
#else
#define WEIGHT_VEC vec4
#endif

layout(local_size_x = VKFACE_WG_FC) in;

layout(constant_id = 0) const uint K = 1;          // input features
layout(constant_id = 1) const uint OUTPUTS = 1;    // output features of this chunk
layout(constant_id = 2) const uint FEATURES = 1;   // output features of the whole layer
layout(constant_id = 3) const bool RELU = false;
layout(constant_id = 4) const uint K_SPLIT = 1;
layout(constant_id = 5) const uint OUT_VEC4 = 1;
layout(constant_id = 6) const uint BATCH_TILE = 1;
layout(constant_id = 7) const uint PHASE = 0;

const uint O4 = (OUTPUTS + 3) / 4;
const uint GROUPS = (O4 + OUT_VEC4 - 1) / OUT_VEC4;
const uint K_SLICE = (K + K_SPLIT - 1) / K_SPLIT;

layout(std430, binding = 0) readonly buffer Input { float src[]; };
layout(std430, binding = 1) readonly buffer Weights { WEIGHT_VEC weights[]; };
layout(std430, binding = 2) readonly buffer Bias { float bias[]; };
layout(std430, binding = 3) buffer Output { float dst[]; };
layout(std430, binding = 4) buffer Scratch { float partial[]; };
layout(push_constant) uniform Push { FullyConnectedParams p; };

float finish(float v) {
    return RELU ? relu(v) : v;
}

void reducePartials() {
    const uint o = linearGroup() * VKFACE_WG_FC + gl_LocalInvocationID.x;
    const uint n = gl_WorkGroupID.z;
    if (o >= OUTPUTS || n >= p.batch) {
        return;
    }
    const uint feature = p.featureBegin + o;
    float sum = bias[feature];
    for (uint s = 0; s < K_SPLIT; ++s) {
        sum += partial[(s * p.batch + n) * FEATURES + feature];
    }
    dst[p.outOffset + n * p.outBatchStride + feature] = finish(sum);
}

void main() {
    if (PHASE == 1) {
        reducePartials();
        return;
    }
    const uint g = gl_GlobalInvocationID.x;
    const uint slice = gl_WorkGroupID.y;
    const uint n0 = gl_WorkGroupID.z * BATCH_TILE;
    if (g >= GROUPS || n0 >= p.batch) {
        return;
    }
    const uint k0 = slice * K_SLICE;
    const uint k1 = min(k0 + K_SLICE, K);

    vec4 acc[BATCH_TILE][OUT_VEC4];
    for (uint b = 0; b < BATCH_TILE; ++b) {
        for (uint v = 0; v < OUT_VEC4; ++v) {
            acc[b][v] = vec4(0.0);
        }
    }
    // Batch items past the end read item n0 again (always in bounds) and are not stored.
    uint inBase[BATCH_TILE];
    for (uint b = 0; b < BATCH_TILE; ++b) {
        inBase[b] = p.inOffset + min(n0 + b, p.batch - 1) * p.inBatchStride;
    }
    for (uint k = k0; k < k1; ++k) {
        vec4 w[OUT_VEC4];
        for (uint v = 0; v < OUT_VEC4; ++v) {
            w[v] = vec4(weights[k * (GROUPS * OUT_VEC4) + g * OUT_VEC4 + v]);
        }
        for (uint b = 0; b < BATCH_TILE; ++b) {
            const float x = src[inBase[b] + k];
            for (uint v = 0; v < OUT_VEC4; ++v) {
                acc[b][v] += x * w[v];
            }
        }
    }

    for (uint b = 0; b < BATCH_TILE; ++b) {
        const uint n = n0 + b;
        if (n >= p.batch) {
            break;
        }
        for (uint v = 0; v < OUT_VEC4; ++v) {
            for (uint c = 0; c < 4; ++c) {
                const uint o = (g * OUT_VEC4 + v) * 4 + c;
                if (o >= OUTPUTS) {
                    continue;
                }
                const uint feature = p.featureBegin + o;
                if (K_SPLIT == 1) {
                    dst[p.outOffset + n * p.outBatchStride + feature] = finish(acc[b][v][c] + bias[feature]);
                } else {
                    partial[(slice * p.batch + n) * FEATURES + feature] = acc[b][v][c];
                }
            }
        }
    }
}
