#version 460
// Fully connected layer, y[n][o] = act(sum_k W[o][k] x[n][k] + b[o]), for one chunk of the output features
// (a weight matrix larger than one storage-buffer binding is split by output features; see the host op).
// Weights are packed in 32-bit words as WEIGHT_FORMAT says (config.h VKFACE_WEIGHTS_*): fp32, fp16 pairs or
// int8 quads with one scale per output. Accumulation is fp32.
//
// The input features are dealt out across lanes: invocation s of output group g handles features
// k = u * SLICES + s for u < K_STEPS (or in quads, QUAD_ORDER), straight-line (loops of loads cost far more
// than straight-line code on CPU drivers), with the weights stored so that adjacent lanes read adjacent 16-byte
// words and each subgroup one contiguous stream (WEIGHT_INDEX). Each subgroup then adds its lanes' sums (with
// SUBGROUP_REDUCE; else every lane keeps its own), leaving PARTIALS partial sums per output, which PHASE 1 adds
// up with the bias, scale and activation. Where one subgroup (or one invocation) covers all of a group's input
// features, PARTIALS is 1 and phase 0 finishes the outputs itself: there is no second pass.
// Bindings: 0 input (N x K views), 1 weights of this chunk (uvec4), 2 bias (all features), 3 output,
// 4 partial sums [batch][PARTIALS][all features], 5 int8 scales (all features), 6 the same weights as a
// uniform texel buffer (RGBA32UI), read instead of binding 1 when TEXEL_WEIGHTS: lavapipe fetches a 16-byte
// texel with one vector load per lane but loads storage buffers lane by lane (an RGBA8 view of int8 weights,
// which it fetches inline with vpgatherdd, was 2.4x slower: BENCHMARKS.md); 7 the input as an R32F uniform
// texel buffer, read instead of binding 0 when TEXEL_INPUT (p.inOffset then counts from its start); 8 with
// FUSED_SUM, one counter per batch tile and output group of the whole layer, zero between dispatches.
// Dispatch, phase 0: x = SLICES / WG_SIZE, y = groups, z = batch tiles; phase 1 (only where PARTIALS > 1): x/y
// fold over features, z = batch.
#extension GL_EXT_control_flow_attributes : require
#include "config.h"
#include "common.glsl"

// Built a second time without subgroup operations (fully_connected_plain) for devices that lack subgroup
// arithmetic in compute shaders; the SPIR-V of this one declares the capability.
#ifndef VKFACE_NO_SUBGROUPS
#extension GL_KHR_shader_subgroup_basic : enable
#extension GL_KHR_shader_subgroup_arithmetic : enable
#endif

layout(local_size_x_id = 13) in;

VKFACE_FULLY_CONNECTED_CONSTANTS(VKFACE_SPEC_DECLARE) // kernels/config.h
// CPU drivers keep a loop's accumulators in memory and blend every update with the loop's lane mask: hence
// UNROLL_STEPS. QUAD_ORDER: step u of slice s is feature k = 4 * ((u / 4) * SLICES + s) + u % 4, so that an
// invocation's steps 4i .. 4i + 3 take four consecutive features (the host packs the weights to match; K and
// K_STEPS are multiples of 4). With VEC4_INPUT (and TEXEL_INPUT) the input view is RGBA32F and one fetch brings
// the four: p.inOffset and p.inBatchStride, counted in floats from the view's start, are then multiples of 4.
// Without it (an input view that is not so aligned) each feature is fetched on its own. LANE_BLOCK slices per
// block of the weight layout (a subgroup's, at most 8): the weights of adjacent slices are stored step after step,
// so that a block's lanes read one contiguous stream (WEIGHT_INDEX).

// Unrolled steps fetched at once (see FETCH_STEP): 2, or a quad with VEC4_INPUT; the fastest on lavapipe of 1,
// 2, 4 and 8 (docs/benchmarks/from-code.md).
const uint STEP_GROUP = VEC4_INPUT ? 4 : 2;
const uint STEP_SLOTS = UNROLL_STEPS ? STEP_GROUP : 1;
const uint PER_WORD = WEIGHT_FORMAT == VKFACE_WEIGHTS_FP32 ? 1 : (WEIGHT_FORMAT == VKFACE_WEIGHTS_FP16 ? 2 : 4);
const uint VEC4S = WORDS * PER_WORD; // vec4s of weights per invocation per feature
const uint OUTPUTS_PER = VEC4S * 4;
const uint GROUPS = (OUTPUTS + OUTPUTS_PER - 1) / OUTPUTS_PER;
const uint SLICES = (K + K_STEPS - 1) / K_STEPS;
const uint LAYER_GROUPS = (FEATURES + OUTPUTS_PER - 1) / OUTPUTS_PER; // output groups of the whole layer
const uint SLICE_BLOCKS = (SLICES + LANE_BLOCK - 1) / LANE_BLOCK;

layout(std430, binding = 0) readonly buffer Input { float src[]; };
layout(std430, binding = 1) readonly buffer Weights { uvec4 weights[]; };
layout(std430, binding = 2) readonly buffer Bias { float bias[]; };
layout(std430, binding = 3) writeonly buffer Output { float dst[]; };
layout(std430, binding = 4) coherent buffer Partials { float partial[]; };
layout(std430, binding = 5) readonly buffer Scales { float scales[]; };
layout(binding = 6) uniform usamplerBuffer weightTexels;
layout(binding = 7) uniform samplerBuffer inputTexels;
layout(std430, binding = 8) coherent buffer Counters { uint counters[]; };
layout(push_constant) uniform Push { FullyConnectedParams p; };

shared bool lastGroup;

// The j-th vec4 of weights held in `w`. Int8: byte c of a word is (q + 128), taken in place as
// (q + 128) * 256^c (the top byte shifted down), one mask and one conversion per weight where a sign
// extension would take two shifts; the factor 256^-c is applied to the sums, and the 128 comes off as
// 128 * (the sum of the inputs).
const vec4 INT8_PLACE = vec4(1.0, 1.0 / 256.0, 1.0 / 65536.0, 1.0);
vec4 unpackWeights(uvec4 w, uint j) {
    if (WEIGHT_FORMAT == VKFACE_WEIGHTS_FP32) {
        return uintBitsToFloat(w);
    } else if (WEIGHT_FORMAT == VKFACE_WEIGHTS_FP16) {
        return j == 0 ? vec4(unpackHalf2x16(w.x), unpackHalf2x16(w.y)) : vec4(unpackHalf2x16(w.z), unpackHalf2x16(w.w));
    } else {
        const uint word = w[j];
        return vec4(ivec4(word & 0xffu, word & 0xff00u, word & 0xff0000u, word >> 24));
    }
}

// The output of `feature` (of the whole layer) for item n from its (int8: unscaled) sum.
void finish(uint n, uint feature, float sum) {
    if (WEIGHT_FORMAT == VKFACE_WEIGHTS_INT8) {
        sum *= scales[feature];
    }
    sum += bias[feature];
    dst[p.outOffset + n * p.outBatchStride + feature] = RELU ? relu(sum) : sum;
}

void reducePartials() {
    const uint o = linearGroup() * WG_SIZE + gl_LocalInvocationID.x;
    const uint n = gl_WorkGroupID.z;
    if (o >= OUTPUTS || n >= p.batch) {
        return;
    }
    const uint feature = p.featureBegin + o;
    float sum = 0.0;
    for (uint i = 0; i < PARTIALS; ++i) {
        sum += partial[(n * PARTIALS + i) * FEATURES + feature];
    }
    finish(n, feature, sum);
}

// The uvec4 of weights for `word` of input feature step `step` of this invocation, in the layout
// [groups][slice blocks][K_STEPS][LANE_BLOCK][WORDS]: the lanes of a block, which take adjacent slices, read
// adjacent 16-byte words at each step (coalesced on GPUs) and, step after step, one contiguous stream of memory,
// which CPU drivers' hardware prefetchers follow (with the steps outermost every step of a subgroup was a new
// stretch, 301 KB from the last for the paper's fc1, which then took 3 - 15% longer on lavapipe).
#define WEIGHT_INDEX(step, word) \
    ((((g * SLICE_BLOCKS + sc / LANE_BLOCK) * K_STEPS + (step)) * LANE_BLOCK + sc % LANE_BLOCK) * WORDS + (word))

// Input feature step u of this invocation, in two parts written once and expanded in the unrolled and the
// looped form: FETCH_STEP reads its inputs and weights into slot i, ACCUMULATE_STEP does the multiply-adds of
// slot i. Unrolled, the steps go in groups of STEP_GROUP, all fetched before any arithmetic: lavapipe
// fetches a texel through an out-of-line call that clobbers every vector register, so the accumulators are
// saved and restored around each fetch, once per group instead of once per fetch. Features past K have zero
// weights (the host pads them); their input index is clamped.
#define FETCH_STEP(u, i)                                                                            \
{                                                                                                   \
    const uint step = (u);                                                                          \
    if (VEC4_INPUT) {                                                                               \
        if (step % 4 == 0) {                                                                        \
            const uint q = min((step / 4) * SLICES + sc, K / 4 - 1);                                \
            for (uint b = 0; b < BATCH_TILE; ++b) {                                                 \
                xq[b] = texelFetch(inputTexels, int(inBase[b] / 4 + q));                            \
            }                                                                                       \
        }                                                                                           \
        for (uint b = 0; b < BATCH_TILE; ++b) {                                                     \
            xs[i][b] = xq[b][step % 4];                                                             \
        }                                                                                           \
    } else {                                                                                        \
        const uint k = min(QUAD_ORDER ? 4 * ((step / 4) * SLICES + sc) + step % 4                  \
                                      : step * SLICES + sc, K - 1);                                 \
        for (uint b = 0; b < BATCH_TILE; ++b) {                                                     \
            xs[i][b] = TEXEL_INPUT ? texelFetch(inputTexels, int(inBase[b] + k)).x : src[inBase[b] + k];\
        }                                                                                           \
    }                                                                                               \
    for (uint word = 0; word < WORDS; ++word) {                                                     \
        const uint index = WEIGHT_INDEX(step, word);                                                \
        ws[i][word] = TEXEL_WEIGHTS ? texelFetch(weightTexels, int(index)) : weights[index];        \
    }                                                                                               \
}
#define ACCUMULATE_STEP(i)                                                                          \
{                                                                                                   \
    [[unroll]] for (uint b = 0; b < BATCH_TILE; ++b) {                                              \
        inputSum[b] += xs[i][b];                                                                    \
    }                                                                                               \
    [[unroll]] for (uint word = 0; word < WORDS; ++word) {                                          \
        [[unroll]] for (uint j = 0; j < PER_WORD; ++j) {                                            \
            const vec4 wv = unpackWeights(ws[i][word], j);                                          \
            [[unroll]] for (uint b = 0; b < BATCH_TILE; ++b) {                                      \
                acc[b][word * PER_WORD + j] = fma(vec4(xs[i][b]), wv, acc[b][word * PER_WORD + j]); \
            }                                                                                       \
        }                                                                                           \
    }                                                                                               \
}

void main() {
    if (PHASE == 1) {
        reducePartials();
        return;
    }
    const uint s = gl_GlobalInvocationID.x;
    const uint g = gl_WorkGroupID.y;
    const uint n0 = gl_WorkGroupID.z * BATCH_TILE;
    // Lanes past the last slice take part in the subgroup sum with zeros; their loads stay in bounds.
    const bool inRange = s < SLICES && n0 < p.batch;
    const uint sc = min(s, SLICES - 1);

    vec4 acc[BATCH_TILE][VEC4S];
    float inputSum[BATCH_TILE]; // int8: the sum of this invocation's inputs, for the offset of 128
    uint inBase[BATCH_TILE];
    for (uint b = 0; b < BATCH_TILE; ++b) {
        for (uint v = 0; v < VEC4S; ++v) {
            acc[b][v] = vec4(0.0);
        }
        inputSum[b] = 0.0;
        inBase[b] = p.inOffset + min(n0 + b, p.batch - 1) * p.inBatchStride;
    }
    float xs[STEP_SLOTS][BATCH_TILE];
    vec4 xq[BATCH_TILE]; // VEC4_INPUT: the four features of the current quad of steps
    uvec4 ws[STEP_SLOTS][WORDS];
    if (UNROLL_STEPS) {
        [[unroll]] for (uint u0 = 0; u0 < K_STEPS; u0 += STEP_GROUP) {
            [[unroll]] for (uint i = 0; i < STEP_GROUP; ++i) {
                if (u0 + i < K_STEPS) {
                    FETCH_STEP(u0 + i, i)
                }
            }
            [[unroll]] for (uint i = 0; i < STEP_GROUP; ++i) {
                if (u0 + i < K_STEPS) {
                    ACCUMULATE_STEP(i)
                }
            }
        }
    } else {
        for (uint u = 0; u < K_STEPS; ++u) {
            FETCH_STEP(u, 0)
            ACCUMULATE_STEP(0)
        }
    }

#ifndef VKFACE_NO_SUBGROUPS
    const uint slot = SUBGROUP_REDUCE ? (gl_WorkGroupID.x * gl_NumSubgroups + gl_SubgroupID) : s;
#else
    const uint slot = s;
#endif
    for (uint b = 0; b < BATCH_TILE; ++b) {
        const uint n = n0 + b;
        for (uint v = 0; v < VEC4S; ++v) {
            vec4 sum = acc[b][v];
            if (WEIGHT_FORMAT == VKFACE_WEIGHTS_INT8) {
                sum = sum * INT8_PLACE - 128.0 * inputSum[b];
            }
            sum = inRange ? sum : vec4(0.0);
            bool writer = inRange;
#ifndef VKFACE_NO_SUBGROUPS
            if (SUBGROUP_REDUCE) {
                sum = subgroupAdd(sum);
                writer = subgroupElect();
            }
#endif
            for (uint c = 0; c < 4; ++c) {
                const uint o = g * OUTPUTS_PER + v * 4 + c;
                if (writer && n < p.batch && o < OUTPUTS && slot < PARTIALS) {
                    if (PARTIALS == 1) {
                        finish(n, p.featureBegin + o, sum[c]);
                    } else {
                        partial[(n * PARTIALS + slot) * FEATURES + p.featureBegin + o] = sum[c];
                    }
                }
            }
        }
    }
    if (FUSED_SUM && PARTIALS > 1) {
        // Each workgroup makes its partial sums visible, then counts itself in; the one that completes the
        // count (every workgroup along x has written its partial sums of this group) adds them up and zeroes
        // the counter for the next dispatch.
        memoryBarrierBuffer();
        barrier();
        if (gl_LocalInvocationIndex == 0) {
            const uint counter = gl_WorkGroupID.z * LAYER_GROUPS + p.featureBegin / OUTPUTS_PER + g;
            lastGroup = atomicAdd(counters[counter], 1u) == gl_NumWorkGroups.x - 1u;
            if (lastGroup) {
                atomicExchange(counters[counter], 0u);
            }
        }
        barrier();
        if (lastGroup) {
            memoryBarrierBuffer();
            for (uint i = gl_LocalInvocationIndex; i < BATCH_TILE * OUTPUTS_PER; i += WG_SIZE) {
                const uint n = n0 + i / OUTPUTS_PER, o = g * OUTPUTS_PER + i % OUTPUTS_PER;
                if (n < p.batch && o < OUTPUTS) {
                    const uint feature = p.featureBegin + o;
                    float sum = 0.0;
                    for (uint q = 0; q < PARTIALS; ++q) {
                        sum += partial[(n * PARTIALS + q) * FEATURES + feature];
                    }
                    finish(n, feature, sum);
                }
            }
        }
    }
}
