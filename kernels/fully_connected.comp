#version 460
// Fully connected layer, y[n][o] = act(sum_k W[o][k] x[n][k] + b[o]), for one chunk of the output features
// (a weight matrix larger than one storage-buffer binding is split by output features; see the host op).
// Weights are packed in 32-bit words as WEIGHT_FORMAT says (config.h VKFACE_WEIGHTS_*): fp32, fp16 pairs or
// int8 quads with one scale per output. Accumulation is fp32.
// Bindings: 0 input (N x K views); 1 weights of this chunk as uvec4s, laid out [K][groups][WORDS] so that
// adjacent invocations read adjacent uvec4s of the same k; 2 bias (all features); 3 output; 4 split-K partial
// sums [K_SPLIT][batch][all features]; 5 int8 scales (all features).
// An invocation computes OUTPUTS_PER = WORDS * 4 * weightsPerWord outputs for BATCH_TILE items over a
// slice of K, unrolled UNROLL k at a time (loops of loads cost much more than straight-line ones on CPU drivers).
// PHASE 0: with K_SPLIT = 1 it finishes the outputs, else it writes partial sums; PHASE 1 adds them up.
// Dispatch, phase 0: x = groups / WG, y = K_SPLIT, z = batch tiles; phase 1: x/y fold over features, z = batch.
#include "config.h"
#include "common.glsl"

layout(local_size_x = VKFACE_WG_FC) in;

layout(constant_id = 0) const uint K = 1;          // input features
layout(constant_id = 1) const uint OUTPUTS = 1;    // output features of this chunk
layout(constant_id = 2) const uint FEATURES = 1;   // output features of the whole layer
layout(constant_id = 3) const bool RELU = false;
layout(constant_id = 4) const uint K_SPLIT = 1;
layout(constant_id = 5) const uint WORDS = 1;      // uvec4s per invocation per k
layout(constant_id = 6) const uint BATCH_TILE = 1;
layout(constant_id = 7) const uint PHASE = 0;
layout(constant_id = 8) const uint WEIGHT_FORMAT = VKFACE_WEIGHTS_FP32;
layout(constant_id = 9) const uint UNROLL = 8;

const uint PER_WORD = WEIGHT_FORMAT == VKFACE_WEIGHTS_FP32 ? 1 : (WEIGHT_FORMAT == VKFACE_WEIGHTS_FP16 ? 2 : 4);
const uint VEC4S = WORDS * PER_WORD;          // vec4s of weights per invocation per k
const uint OUTPUTS_PER = VEC4S * 4;
const uint GROUPS = (OUTPUTS + OUTPUTS_PER - 1) / OUTPUTS_PER;
const uint K_SLICE = (K + K_SPLIT - 1) / K_SPLIT;

layout(std430, binding = 0) readonly buffer Input { float src[]; };
layout(std430, binding = 1) readonly buffer Weights { uvec4 weights[]; };
layout(std430, binding = 2) readonly buffer Bias { float bias[]; };
layout(std430, binding = 3) buffer Output { float dst[]; };
layout(std430, binding = 4) buffer Scratch { float partial[]; };
layout(std430, binding = 5) readonly buffer Scales { float scales[]; };
layout(push_constant) uniform Push { FullyConnectedParams p; };

// The j-th vec4 of weights held in `w`.
vec4 unpackWeights(uvec4 w, uint j) {
    if (WEIGHT_FORMAT == VKFACE_WEIGHTS_FP32) {
        return uintBitsToFloat(w);
    } else if (WEIGHT_FORMAT == VKFACE_WEIGHTS_FP16) {
        return j == 0 ? vec4(unpackHalf2x16(w.x), unpackHalf2x16(w.y)) : vec4(unpackHalf2x16(w.z), unpackHalf2x16(w.w));
    } else {
        const uint word = w[j];
        return vec4(ivec4(uvec4(word) << uvec4(24, 16, 8, 0)) >> 24);
    }
}

float finish(uint feature, float sum) {
    if (WEIGHT_FORMAT == VKFACE_WEIGHTS_INT8) {
        sum *= scales[feature];
    }
    const float v = sum + bias[feature];
    return RELU ? relu(v) : v;
}

void reducePartials() {
    const uint o = linearGroup() * VKFACE_WG_FC + gl_LocalInvocationID.x;
    const uint n = gl_WorkGroupID.z;
    if (o >= OUTPUTS || n >= p.batch) {
        return;
    }
    const uint feature = p.featureBegin + o;
    float sum = 0.0;
    for (uint s = 0; s < K_SPLIT; ++s) {
        sum += partial[(s * p.batch + n) * FEATURES + feature];
    }
    dst[p.outOffset + n * p.outBatchStride + feature] = finish(feature, sum);
}

vec4 acc[BATCH_TILE][VEC4S];
uint inBase[BATCH_TILE];

void accumulate(uint g, uint k) {
    for (uint word = 0; word < WORDS; ++word) {
        const uvec4 w = weights[(k * GROUPS + g) * WORDS + word];
        for (uint j = 0; j < PER_WORD; ++j) {
            const vec4 wv = unpackWeights(w, j);
            for (uint b = 0; b < BATCH_TILE; ++b) {
                acc[b][word * PER_WORD + j] += src[inBase[b] + k] * wv;
            }
        }
    }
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
    for (uint b = 0; b < BATCH_TILE; ++b) {
        for (uint v = 0; v < VEC4S; ++v) {
            acc[b][v] = vec4(0.0);
        }
        // Batch items past the end read item n0 again (always in bounds) and are not stored.
        inBase[b] = p.inOffset + min(n0 + b, p.batch - 1) * p.inBatchStride;
    }
    uint k = k0;
    for (; k + UNROLL <= k1; k += UNROLL) {
        for (uint u = 0; u < UNROLL; ++u) {
            accumulate(g, k + u);
        }
    }
    for (; k < k1; ++k) {
        accumulate(g, k);
    }

    for (uint b = 0; b < BATCH_TILE; ++b) {
        const uint n = n0 + b;
        if (n >= p.batch) {
            break;
        }
        for (uint v = 0; v < VEC4S; ++v) {
            for (uint c = 0; c < 4; ++c) {
                // Packed words interleave outputs: word `word`, element j*4 + c of it.
                const uint o = g * OUTPUTS_PER + v * 4 + c;
                if (o >= OUTPUTS) {
                    continue;
                }
                const uint feature = p.featureBegin + o;
                if (K_SPLIT == 1) {
                    dst[p.outOffset + n * p.outBatchStride + feature] = finish(feature, acc[b][v][c]);
                } else {
                    partial[(slice * p.batch + n) * FEATURES + feature] = acc[b][v][c];
                }
            }
        }
    }
}
