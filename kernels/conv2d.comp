#version 460
// 2-D convolution as ONNX Conv (cross-correlation; group 1), with bias, an optional fused ReLU and an optional
// fused max pool (POOL_H x POOL_W windows at that stride, no padding, floor mode: ONNX MaxPool applied to the
// convolution's (ReLU's) output).
// Bindings: 0 input NCHW; 1 weights, packed by the host op in 16-byte words as [Cout/(4*OC_VEC4)][Cin][KH]
// [ROW_WORDS]: each kernel row's K_W*OC_VEC4 vec4s of four output channels (zero-padded to whole OC_VEC4
// groups) in [kw][v] order, PER_WORD to a word as WEIGHT_FORMAT says (fp32, or fp16 with each 32-bit word the
// halves of two channels, low first); 2 bias vec4[Cout/4]; 3 output NCHW; 4 the weights again as a uniform
// texel buffer (RGBA32UI), read instead of binding 1 when TEXEL_WEIGHTS (CPU drivers fetch texels with vector
// gathers but load storage buffers lane by lane); 5 the input as an R32F uniform texel buffer, read instead of
// binding 0 when TEXEL_INPUT (p.inOffset then counts from its start).
// Each invocation computes OX_BLOCK consecutive outputs of one row for OC_VEC4*4 output channels, so every
// input value loaded feeds OC_VEC4*4*K_W multiply-adds and every weight vec4 OX_BLOCK of them. With a pool,
// it computes those outputs for the POOL_H rows of one pooled row in turn, keeping the running maximum, and
// writes OX_BLOCK / POOL_W pooled outputs: the convolution's output never reaches memory.
// Several instances of the same shapes (p.instances: e.g. the towers of frame t and frame t-k) can share one
// dispatch, each with its own input and output offsets and weight set (p.weightSet[i]); bindings 1, 2 and 4
// then hold the op's weight sets one after another, and bindings 0, 3 and 5 span every instance's tensors.
// Dispatch: x/y fold over ceil(Wused/OX_BLOCK)*Hres items; z = instances * batch * channel groups.
#extension GL_EXT_control_flow_attributes : require
#include "config.h"
#include "common.glsl"

// The workgroup size is a specialization too (constant 17), so that a layer with few outputs per channel
// group does not leave most lanes of a 64-wide group idle.
layout(local_size_x_id = 17) in;

VKFACE_CONV2D_CONSTANTS(VKFACE_SPEC_DECLARE) // kernels/config.h

const uint RES_H = H_OUT / POOL_H; // the output written: the pooled one, or the convolution's
const uint RES_W = W_OUT / POOL_W;
const uint USED_W = RES_W * POOL_W; // convolution columns that feed it
const uint RES_BLOCK = OX_BLOCK / POOL_W;

const uint X_BLOCKS = (USED_W + OX_BLOCK - 1) / OX_BLOCK;
const uint IN_SPAN = (OX_BLOCK - 1) * STRIDE_W + (K_W - 1) * DIL_W + 1;
const uint OC_GROUPS = (C_OUT + 4 * OC_VEC4 - 1) / (4 * OC_VEC4);
const uint PER_WORD = WEIGHT_FORMAT == VKFACE_WEIGHTS_FP16 ? 2 : 1; // vec4s of weights per 16-byte word
const uint ROW_WORDS = (K_W * OC_VEC4 + PER_WORD - 1) / PER_WORD;  // words per kernel row of a channel group
const uint ROW_TEXELS = (IN_SPAN + 6) / 4; // vec4s that hold IN_SPAN floats starting anywhere in the first
// No padding: every input a written output needs lies inside the input, so the row and column masks can go
// (what a block reads past the right edge feeds only outputs past W_OUT, which are not written).
const bool UNPADDED = PAD_TOP == 0 && PAD_LEFT == 0 && (H_OUT - 1) * STRIDE_H + (K_H - 1) * DIL_H + 1 <= H_IN &&
                      (W_OUT - 1) * STRIDE_W + (K_W - 1) * DIL_W + 1 <= W_IN;

layout(std430, binding = 0) readonly buffer Input { float src[]; };
layout(std430, binding = 1) readonly buffer Weights { uvec4 weights[]; };
layout(std430, binding = 2) readonly buffer Bias { vec4 bias[]; };
layout(std430, binding = 3) writeonly buffer Output { float dst[]; };
layout(binding = 4) uniform usamplerBuffer weightTexels;
layout(binding = 5) uniform samplerBuffer inputTexels;
layout(push_constant) uniform Push { Conv2dParams p; };

// The vec4 of weights in place `slot` (< PER_WORD) of a 16-byte word.
vec4 unpackWeights(uvec4 word, uint slot) {
    if (WEIGHT_FORMAT == VKFACE_WEIGHTS_FP16) {
        return slot == 0 ? vec4(unpackHalf2x16(word.x), unpackHalf2x16(word.y))
                         : vec4(unpackHalf2x16(word.z), unpackHalf2x16(word.w));
    }
    return uintBitsToFloat(word);
}

// One row of the kernel for input channel ci: written once, expanded in the looped and the unrolled row loop.
// All of the row's inputs and weights are fetched before its arithmetic: lavapipe fetches a texel through an
// out-of-line call that clobbers every vector register, so the accumulators are saved and restored around
// each fetch, and fetching first does that once per row instead of once per weight. The arithmetic's loops
// are unrolled explicitly: left to itself, NIR kept them as loops for wide blocks (12 columns x 8 channels),
// several times slower on lavapipe.
#define ACCUMULATE_ROW(ci, kh)                                                                      \
{                                                                                                   \
    const int iy = iy0 + int(kh * DIL_H);                                                           \
    const bool rowInside = iy >= 0 && iy < int(H_IN);                                               \
    const uint rowBase = inBase + (ci * H_IN + uint(clamp(iy, 0, int(H_IN) - 1))) * W_IN;           \
    float row[IN_SPAN];                                                                             \
    if (ROW_VEC4) {                                                                                 \
        /* Left padding can start the segment before the view's first element: floor division, */  \
        /* and the texels before it (clamped) feed only masked columns. */                          \
        const int start = int(rowBase) + ix0;                                                       \
        const uint shift = uint(start) & 3u;                                                        \
        const int last = textureSize(inputTexels) - 1;                                              \
        vec4 t[ROW_TEXELS];                                                                         \
        for (uint i = 0; i < ROW_TEXELS; ++i) {                                                     \
            const int at = (start >> 2) + int(i);                                                   \
            t[i] = texelFetch(inputTexels, min(PAD_LEFT > 0 ? max(at, 0) : at, last));              \
        }                                                                                           \
        for (uint j = 0; j < IN_SPAN; ++j) {                                                        \
            const float a = t[j / 4][j % 4], b = t[(j + 1) / 4][(j + 1) % 4];                       \
            const float c = t[(j + 2) / 4][(j + 2) % 4], d = t[(j + 3) / 4][(j + 3) % 4];           \
            const float v = shift == 0u ? a : (shift == 1u ? b : (shift == 2u ? c : d));            \
            const bool inside = (PAD_LEFT == 0 || ix0 + int(j) >= 0) && ix0 + int(j) < int(W_IN);   \
            row[j] = (unpadded || (rowInside && inside)) ? v : 0.0;                                 \
        }                                                                                           \
    } else {                                                                                        \
        for (uint j = 0; j < IN_SPAN; ++j) {                                                        \
            const int ix = ix0 + int(j);                                                            \
            const uint index = rowBase + uint(clamp(ix, 0, int(W_IN) - 1));                         \
            const float v = TEXEL_INPUT ? texelFetch(inputTexels, int(index)).x : src[index];       \
            row[j] = (rowInside && ix >= 0 && ix < int(W_IN)) ? v : 0.0;                            \
        }                                                                                           \
    }                                                                                               \
    uvec4 words[ROW_WORDS];                                                                         \
    for (uint i = 0; i < ROW_WORDS; ++i) {                                                          \
        const uint index = ((wGroup * C_IN + ci) * K_H + kh) * ROW_WORDS + i;                       \
        words[i] = TEXEL_WEIGHTS ? texelFetch(weightTexels, int(index)) : weights[index];           \
    }                                                                                               \
    [[unroll]] for (uint kw = 0; kw < K_W; ++kw) {                                                  \
        [[unroll]] for (uint v = 0; v < OC_VEC4; ++v) {                                             \
            const uint f = kw * OC_VEC4 + v;                                                        \
            const vec4 w = unpackWeights(words[f / PER_WORD], f % PER_WORD);                        \
            [[unroll]] for (uint x = 0; x < OX_BLOCK; ++x) {                                        \
                acc[v][x] = fma(vec4(row[x * STRIDE_W + kw * DIL_W]), w, acc[v][x]);                \
            }                                                                                       \
        }                                                                                           \
    }                                                                                               \
}

void main() {
    const uint item = linearGroup() * WG_SIZE + gl_LocalInvocationID.x;
    const uint group = gl_WorkGroupID.z % OC_GROUPS;
    const uint n = (gl_WorkGroupID.z / OC_GROUPS) % p.batch;
    const uint instance = gl_WorkGroupID.z / OC_GROUPS / p.batch;
    if (item >= X_BLOCKS * RES_H || instance >= p.instances) {
        return;
    }
    // The channel group counted from the first weight set: the sets before this instance's, then `group`.
    const uint wGroup = p.weightSet[instance] * OC_GROUPS + group;
    const uint ry = item / X_BLOCKS;
    const uint ox0 = (item % X_BLOCKS) * OX_BLOCK;
    // A variable, not a constant: glslang emits the short-circuit specialization-constant expression at its
    // first use, which would not dominate its use in the other expansion of ACCUMULATE_ROW.
    bool unpadded = UNPADDED;

    vec4 best[OC_VEC4][RES_BLOCK];
    for (uint r = 0; r < POOL_H; ++r) {
        const uint oy = ry * POOL_H + r;
        vec4 acc[OC_VEC4][OX_BLOCK];
        for (uint v = 0; v < OC_VEC4; ++v) {
            const vec4 b = bias[wGroup * OC_VEC4 + v];
            for (uint x = 0; x < OX_BLOCK; ++x) {
                acc[v][x] = b;
            }
        }

        const int iy0 = int(oy * STRIDE_H) - PAD_TOP;
        const int ix0 = int(ox0 * STRIDE_W) - PAD_LEFT;
        const uint inBase = p.inOffset[instance] + n * p.inBatchStride;
        // No branches on positions inside the loops: a branch that differs between lanes makes the loop
        // counters divergent, and then even the weight loads (the same for every lane) become per-lane gathers.
        // Rows and columns outside the input are read clamped and masked to zero instead.
        for (uint ci = 0; ci < C_IN; ++ci) {
            if (UNROLL_ROWS) {
                [[unroll]] for (uint kh = 0; kh < K_H; ++kh) {
                    ACCUMULATE_ROW(ci, kh)
                }
            } else {
                for (uint kh = 0; kh < K_H; ++kh) {
                    ACCUMULATE_ROW(ci, kh)
                }
            }
        }

        // The pool's running maximum; a NaN wins, as in the unfused max pool.
        for (uint v = 0; v < OC_VEC4; ++v) {
            for (uint x = 0; x < OX_BLOCK; ++x) {
                const vec4 a = RELU ? relu(acc[v][x]) : acc[v][x];
                const uint i = x / POOL_W;
                if (r == 0 && x % POOL_W == 0) {
                    best[v][i] = a;
                } else {
                    best[v][i] = mix(best[v][i], a, bvec4(uvec4(greaterThan(a, best[v][i])) | uvec4(isnan(a))));
                }
            }
        }
    }

    const uint outBase = p.outOffset[instance] + n * p.outBatchStride + ry * RES_W;
    const uint rx0 = ox0 / POOL_W;
    for (uint v = 0; v < OC_VEC4; ++v) {
        for (uint x = 0; x < RES_BLOCK; ++x) {
            const uint rx = rx0 + x;
            for (uint c = 0; c < 4; ++c) {
                const uint oc = (group * OC_VEC4 + v) * 4 + c;
                if (rx < RES_W && oc < C_OUT) {
                    dst[outBase + oc * RES_H * RES_W + rx] = best[v][x][c];
                }
            }
        }
    }
}
