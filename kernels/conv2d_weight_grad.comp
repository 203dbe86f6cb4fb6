#version 460
// A convolution's weight and bias gradients over a training batch (no dilation, one group):
//   dW[co][ci][kh][kw] = sum over n, oy, ox of dy[n][co][oy][ox] x[n][ci][oy*SH + kh - PT][ox*SW + kw - PL]
//   db[co]             = sum over n, oy, ox of dy[n][co][oy][ox]
// in two passes. PHASE 0: each invocation owns CO_VEC4 * 4 output channels, one input channel and KH_BLOCK
// kernel rows (all K_W columns) of one split of the batch, and walks its items' output rows in blocks of OX_BLOCK
// columns: each block fetches the output gradient's OX_BLOCK values for its channels and the KH_BLOCK input row
// segments they meet, then does CO_VEC4 * 4 * KH_BLOCK * K_W * OX_BLOCK multiply-adds into registers (no shared
// memory, no barriers: what lavapipe runs fast). It writes its sums, and (the invocations of input channel 0 and
// the first rows) the channels' bias sums, to its split's partial sums. PHASE 1: one invocation per gradient
// value adds the SPLITS partial sums in order (the result reproduces) and writes dW (OIHW) and db.
// Bindings: 0, 1 x and dy as RGBA32F uniform texel buffers (TEXEL_INPUT), else 2, 3 as storage buffers;
// 4 the partial sums ([SPLITS][C_OUT * C_IN * K_H * K_W + C_OUT]); 5 dW; 6 db. A pass binds what it does not
// use to the partial sums (the texel views to a view of them).
// Dispatch: PHASE 0 x over SPLITS * channel groups * C_IN * kernel-row blocks invocations, PHASE 1 over the
// gradient's values (folded into y).
#extension GL_EXT_control_flow_attributes : require
#include "training.h"
#include "common.glsl"

layout(local_size_x_id = 17) in;

VKFACE_CONV2D_WEIGHT_GRAD_CONSTANTS(VKFACE_SPEC_DECLARE) // kernels/training.h

layout(binding = 0) uniform samplerBuffer xTexels;
layout(binding = 1) uniform samplerBuffer dyTexels;
layout(std430, binding = 2) readonly buffer X { float xs[]; };
layout(std430, binding = 3) readonly buffer Dy { float dys[]; };
layout(std430, binding = 4) buffer Partial { float partial[]; };
layout(std430, binding = 5) writeonly buffer Dw { float dw[]; };
layout(std430, binding = 6) writeonly buffer Db { float db[]; };
layout(push_constant) uniform Push { Conv2dWeightGradParams p; };

const uint WEIGHTS = C_OUT * C_IN * K_H * K_W;
const uint SPLIT_FLOATS = WEIGHTS + C_OUT;
const uint CO_GROUPS = (C_OUT + 4 * CO_VEC4 - 1) / (4 * CO_VEC4);
const uint KH_BLOCKS = (K_H + KH_BLOCK - 1) / KH_BLOCK;
const uint X_BLOCKS = (W_OUT + OX_BLOCK - 1) / OX_BLOCK;
const uint X_SPAN = (OX_BLOCK - 1) * STRIDE_W + K_W; // input columns one block of outputs meets
const uint DY_TEXELS = (OX_BLOCK + 6) / 4;           // vec4s that hold OX_BLOCK floats starting anywhere
const uint X_TEXELS = (X_SPAN + 6) / 4;

// The output gradient's floats [start, start + OX_BLOCK) (start >= 0); past the binding: clamped, to be masked.
void loadDy(uint start, out float v[OX_BLOCK]) {
    if (TEXEL_INPUT) {
        const uint shift = start & 3u;
        const int last = textureSize(dyTexels) - 1;
        vec4 t[DY_TEXELS];
        for (uint i = 0; i < DY_TEXELS; ++i) {
            t[i] = texelFetch(dyTexels, min(int(start >> 2) + int(i), last));
        }
        for (uint j = 0; j < OX_BLOCK; ++j) {
            const float a = t[j / 4][j % 4], b = t[(j + 1) / 4][(j + 1) % 4];
            const float c = t[(j + 2) / 4][(j + 2) % 4], d = t[(j + 3) / 4][(j + 3) % 4];
            v[j] = shift == 0u ? a : (shift == 1u ? b : (shift == 2u ? c : d));
        }
    } else {
        const uint last = uint(dys.length()) - 1;
        for (uint j = 0; j < OX_BLOCK; ++j) {
            v[j] = dys[min(start + j, last)];
        }
    }
}

// The input's floats [start, start + X_SPAN), start possibly before the binding's first (left padding): floor
// division, and what lies outside is clamped, to be masked.
void loadX(int start, out float v[X_SPAN]) {
    if (TEXEL_INPUT) {
        const uint shift = uint(start) & 3u;
        const int last = textureSize(xTexels) - 1;
        vec4 t[X_TEXELS];
        for (uint i = 0; i < X_TEXELS; ++i) {
            const int at = (start >> 2) + int(i);
            t[i] = texelFetch(xTexels, min(PAD_LEFT > 0 ? max(at, 0) : at, last));
        }
        for (uint j = 0; j < X_SPAN; ++j) {
            const float a = t[j / 4][j % 4], b = t[(j + 1) / 4][(j + 1) % 4];
            const float c = t[(j + 2) / 4][(j + 2) % 4], d = t[(j + 3) / 4][(j + 3) % 4];
            v[j] = shift == 0u ? a : (shift == 1u ? b : (shift == 2u ? c : d));
        }
    } else {
        const int last = xs.length() - 1;
        for (uint j = 0; j < X_SPAN; ++j) {
            v[j] = xs[clamp(start + int(j), 0, last)];
        }
    }
}

void sumSplits(uint i) {
    if (i >= SPLIT_FLOATS) {
        return;
    }
    float sum = 0.0;
    for (uint s = 0; s < SPLITS; ++s) {
        sum += partial[p.partialOffset + s * SPLIT_FLOATS + i];
    }
    if (i < WEIGHTS) {
        dw[p.dwOffset + i] = sum;
    } else {
        db[p.dbOffset + i - WEIGHTS] = sum;
    }
}

void main() {
    const uint item = linearGroup() * WG_SIZE + gl_LocalInvocationID.x;
    if (PHASE == 1) {
        sumSplits(item);
        return;
    }
    const uint perSplit = CO_GROUPS * C_IN * KH_BLOCKS;
    const uint split = item / perSplit;
    if (split >= SPLITS) {
        return;
    }
    const uint khb = item % KH_BLOCKS, ci = (item / KH_BLOCKS) % C_IN, g = (item / (KH_BLOCKS * C_IN)) % CO_GROUPS;
    const uint kh0 = khb * KH_BLOCK;

    vec4 acc[CO_VEC4][KH_BLOCK][K_W];
    vec4 biasSum[CO_VEC4];
    for (uint v = 0; v < CO_VEC4; ++v) {
        biasSum[v] = vec4(0.0);
        for (uint r = 0; r < KH_BLOCK; ++r) {
            for (uint kw = 0; kw < K_W; ++kw) {
                acc[v][r][kw] = vec4(0.0);
            }
        }
    }
    const uint n0 = min(split * p.itemsPerSplit, p.batch), n1 = min(n0 + p.itemsPerSplit, p.batch);
    // No branches on positions: values outside the tensors are read clamped and masked to zero, so the loops
    // stay uniform (a divergent branch would make every load a per-lane gather).
    for (uint n = n0; n < n1; ++n) {
        for (uint oy = 0; oy < H_OUT; ++oy) {
            for (uint xb = 0; xb < X_BLOCKS; ++xb) {
                const uint ox0 = xb * OX_BLOCK;
                // Everything this block reads, fetched before its arithmetic (a texel fetch is an out-of-line
                // call on lavapipe that saves and restores the vector registers).
                vec4 d[CO_VEC4][OX_BLOCK];
                [[unroll]] for (uint v = 0; v < CO_VEC4; ++v) {
                    [[unroll]] for (uint c = 0; c < 4; ++c) {
                        const uint co = (g * CO_VEC4 + v) * 4 + c;
                        float seg[OX_BLOCK];
                        loadDy(p.dyOffset + n * p.dyBatchStride + (min(co, C_OUT - 1) * H_OUT + oy) * W_OUT + ox0,
                               seg);
                        [[unroll]] for (uint x = 0; x < OX_BLOCK; ++x) {
                            d[v][x][c] = co < C_OUT && ox0 + x < W_OUT ? seg[x] : 0.0;
                        }
                    }
                }
                float rows[KH_BLOCK][X_SPAN];
                const int ix0 = int(ox0 * STRIDE_W) - PAD_LEFT;
                [[unroll]] for (uint r = 0; r < KH_BLOCK; ++r) {
                    const int iy = int(oy * STRIDE_H + kh0 + r) - PAD_TOP;
                    const bool rowInside = iy >= 0 && iy < int(H_IN) && kh0 + r < K_H;
                    const uint rowBase = p.xOffset + n * p.xBatchStride + (ci * H_IN + uint(clamp(iy, 0, int(H_IN) - 1))) * W_IN;
                    float seg[X_SPAN];
                    loadX(int(rowBase) + ix0, seg);
                    [[unroll]] for (uint j = 0; j < X_SPAN; ++j) {
                        const int ix = ix0 + int(j);
                        rows[r][j] = rowInside && (PAD_LEFT == 0 || ix >= 0) && ix < int(W_IN) ? seg[j] : 0.0;
                    }
                }
                [[unroll]] for (uint v = 0; v < CO_VEC4; ++v) {
                    [[unroll]] for (uint x = 0; x < OX_BLOCK; ++x) {
                        biasSum[v] += d[v][x];
                        [[unroll]] for (uint r = 0; r < KH_BLOCK; ++r) {
                            [[unroll]] for (uint kw = 0; kw < K_W; ++kw) {
                                acc[v][r][kw] = fma(d[v][x], vec4(rows[r][x * STRIDE_W + kw]), acc[v][r][kw]);
                            }
                        }
                    }
                }
            }
        }
    }

    const uint base = p.partialOffset + split * SPLIT_FLOATS;
    for (uint v = 0; v < CO_VEC4; ++v) {
        for (uint c = 0; c < 4; ++c) {
            const uint co = (g * CO_VEC4 + v) * 4 + c;
            if (co >= C_OUT) {
                continue;
            }
            for (uint r = 0; r < KH_BLOCK; ++r) {
                if (kh0 + r < K_H) {
                    for (uint kw = 0; kw < K_W; ++kw) {
                        const uint at = base + ((co * C_IN + ci) * K_H + kh0 + r) * K_W + kw;
                        partial[at] = acc[v][r][kw][c] + (p.accumulate != 0 ? partial[at] : 0.0);
                    }
                }
            }
            if (ci == 0 && khb == 0) {
                const uint at = base + WEIGHTS + co;
                partial[at] = biasSum[v][c] + (p.accumulate != 0 ? partial[at] : 0.0);
            }
        }
    }
}
