#version 460
// Matrix product for training, C = A B (+ C) (+ bias) (ReLU), with operands addressed as dense matrices or
// gathered from NCHW tensors (training.h, VKFACE_GEMM_*), so that one tiled kernel serves a fully connected
// layer's forward and both gradients, and a convolution's batched forward and its weight and input gradients
// (as im2col products whose patches are gathered on the fly, never stored).
// Bindings: 0 A, 1 B, 2 bias (a placeholder when BIAS_MODE is none), 3 C (read too when ACCUMULATE).
// Dispatch: x = ceil(N / GEMM_TILE_N), y = ceil(M / (GEMM_LANES_Y * BLOCK_M)); a workgroup of GEMM_LANES_X x
// GEMM_LANES_Y invocations computes one tile, each invocation a BLOCK_M x GEMM_BLOCK block of it.
#include "training.h"

layout(local_size_x = VKFACE_GEMM_LANES_X, local_size_y = VKFACE_GEMM_LANES_Y) in;

// The operands' modes, the convolution's geometry (for the gathered modes), the pixels per channel of A and C
// in the CHANNELS mode, and the rows per invocation: 4 or VKFACE_GEMM_BLOCK (a product with few rows, a
// convolution's channels, wastes less of a smaller tile). kernels/training.h lists them.
VKFACE_GEMM_CONSTANTS(VKFACE_SPEC_DECLARE)

layout(std430, binding = 0) readonly buffer MatA { float a[]; };
layout(std430, binding = 1) readonly buffer MatB { float b[]; };
layout(std430, binding = 2) readonly buffer Bias { float bias[]; };
layout(std430, binding = 3) buffer MatC { float c[]; };
layout(push_constant) uniform Push { GemmParams p; };

const uint TILE_M = VKFACE_GEMM_LANES_Y * BLOCK_M;
const uint TILE_N = VKFACE_GEMM_TILE_N;
const uint TILE_K = VKFACE_GEMM_TILE_K;
const uint LANES = VKFACE_GEMM_LANES_X * VKFACE_GEMM_LANES_Y;

shared vec4 tileA[TILE_K][TILE_M / 4];
shared vec4 tileB[TILE_K][TILE_N / 4];

// Each lane fills one column of the B tile (TILE_N == LANES) and one k of the A tile, so what depends only on
// that column (a patch's position) or that k is decoded once, not per element.
#if VKFACE_GEMM_TILE_N != VKFACE_GEMM_LANES_X * VKFACE_GEMM_LANES_Y
#error "the B tile must have one column per lane"
#endif

// B's column, decoded: an element's address is base + (what its row adds); y0, x0 place a patch.
struct Column {
    bool valid;
    uint base;
    int y0, x0;
};

Column decodeColumn(uint col) {
    Column c;
    c.valid = col < p.n;
    c.y0 = 0;
    c.x0 = 0;
    if (B_MODE == VKFACE_GEMM_PATCHES) {
        // col = (n, oy, ox) over the output grid.
        const uint n = col / (H_OUT * W_OUT), oy = (col / W_OUT) % H_OUT, ox = col % W_OUT;
        c.base = p.bOffset + n * p.bRowStride;
        c.y0 = int(oy * STRIDE_H) - PAD_TOP;
        c.x0 = int(ox * STRIDE_W) - PAD_LEFT;
    } else if (B_MODE == VKFACE_GEMM_PATCHES_T) {
        // col = (ci, kh, kw).
        const uint ci = col / (K_H * K_W), kh = (col / K_W) % K_H, kw = col % K_W;
        c.base = p.bOffset + ci * H_IN * W_IN;
        c.y0 = int(kh) - PAD_TOP;
        c.x0 = int(kw) - PAD_LEFT;
    } else if (B_MODE == VKFACE_GEMM_GRAD_PATCHES) {
        // col = (n, y, x) over the input grid.
        const uint n = col / (H_IN * W_IN), y = (col / W_IN) % H_IN, x = col % W_IN;
        c.base = p.bOffset + n * p.bRowStride;
        c.y0 = int(y) + PAD_TOP;
        c.x0 = int(x) + PAD_LEFT;
    } else {
        c.base = p.bOffset + col * p.bColStride;
    }
    return c;
}

float loadB(Column c, uint k) {
    if (!c.valid || k >= p.k) {
        return 0.0;
    }
    if (B_MODE == VKFACE_GEMM_PATCHES) {
        // k = (ci, kh, kw): X[n][ci][oy * SH + kh - PT][ox * SW + kw - PL].
        const uint ci = k / (K_H * K_W), kh = (k / K_W) % K_H, kw = k % K_W;
        const int y = c.y0 + int(kh), x = c.x0 + int(kw);
        if (y < 0 || y >= int(H_IN) || x < 0 || x >= int(W_IN)) {
            return 0.0;
        }
        return b[c.base + ci * H_IN * W_IN + uint(y) * W_IN + uint(x)];
    }
    if (B_MODE == VKFACE_GEMM_PATCHES_T) {
        // k = (n, oy, ox): the same element, seen from the other side.
        const uint n = k / (H_OUT * W_OUT), oy = (k / W_OUT) % H_OUT, ox = k % W_OUT;
        const int y = c.y0 + int(oy * STRIDE_H), x = c.x0 + int(ox * STRIDE_W);
        if (y < 0 || y >= int(H_IN) || x < 0 || x >= int(W_IN)) {
            return 0.0;
        }
        return b[c.base + n * p.bRowStride + uint(y) * W_IN + uint(x)];
    }
    if (B_MODE == VKFACE_GEMM_GRAD_PATCHES) {
        // k = (co, kh, kw): dY[n][co][oy][ox] where oy * SH + kh - PT = y, ox * SW + kw - PL = x.
        const uint co = k / (K_H * K_W), kh = (k / K_W) % K_H, kw = k % K_W;
        const int ty = c.y0 - int(kh), tx = c.x0 - int(kw);
        if (ty < 0 || tx < 0 || uint(ty) % STRIDE_H != 0 || uint(tx) % STRIDE_W != 0) {
            return 0.0;
        }
        const uint oy = uint(ty) / STRIDE_H, ox = uint(tx) / STRIDE_W;
        if (oy >= H_OUT || ox >= W_OUT) {
            return 0.0;
        }
        return b[c.base + co * H_OUT * W_OUT + oy * W_OUT + ox];
    }
    return b[c.base + k * p.bRowStride];
}

// What A's element (row, k) adds to aOffset, for one k: the row's share is row * rowScale.
uint decodeK(uint k) {
    if (A_MODE == VKFACE_GEMM_CHANNELS) {
        return (k / A_PLANE) * p.aRowStride + k % A_PLANE;
    }
    if (A_MODE == VKFACE_GEMM_WEIGHTS_T) {
        return (k / (K_H * K_W)) * CIN * K_H * K_W + k % (K_H * K_W);
    }
    return k * p.aColStride;
}

uint rowScale() {
    if (A_MODE == VKFACE_GEMM_CHANNELS) {
        return A_PLANE;
    }
    if (A_MODE == VKFACE_GEMM_WEIGHTS_T) {
        return K_H * K_W;
    }
    return p.aRowStride;
}

uint indexC(uint row, uint col) {
    if (C_MODE == VKFACE_GEMM_CHANNELS) {
        return p.cOffset + (col / C_PLANE) * p.cRowStride + row * C_PLANE + col % C_PLANE;
    }
    return p.cOffset + row * p.cRowStride + col;
}

void main() {
    const uint lane = gl_LocalInvocationID.y * VKFACE_GEMM_LANES_X + gl_LocalInvocationID.x;
    const uint row0 = gl_WorkGroupID.y * TILE_M;
    const uint col0 = gl_WorkGroupID.x * TILE_N;
    // BLOCK_M rows x GEMM_BLOCK columns per invocation, as BLOCK_M rows of GEMM_BLOCK / 4 vec4s.
    const uint V = VKFACE_GEMM_BLOCK / 4, VM = BLOCK_M / 4;
    vec4 acc[BLOCK_M][VKFACE_GEMM_BLOCK / 4];
    for (uint i = 0; i < BLOCK_M; ++i) {
        for (uint v = 0; v < V; ++v) {
            acc[i][v] = vec4(0.0);
        }
    }
    const Column column = decodeColumn(col0 + lane);
    const uint scaleA = rowScale();
    for (uint k0 = 0; k0 < p.k; k0 += TILE_K) {
        // A: this lane's k, rows lane / TILE_K + i * LANES / TILE_K. B: this lane's column, every k.
        {
            const uint kk = lane % TILE_K, k = k0 + kk;
            const uint kOff = p.aOffset + decodeK(k);
            for (uint mm = lane / TILE_K; mm < TILE_M; mm += LANES / TILE_K) {
                const uint row = row0 + mm;
                float v = 0.0;
                if (row < p.m && k < p.k) {
                    v = a[kOff + row * scaleA];
                }
                tileA[kk][mm / 4][mm % 4] = v;
            }
        }
        for (uint kk = 0; kk < TILE_K; ++kk) {
            tileB[kk][lane / 4][lane % 4] = loadB(column, k0 + kk);
        }
        barrier();
        for (uint kk = 0; kk < TILE_K; ++kk) {
            vec4 va[VM], vb[V];
            for (uint v = 0; v < VM; ++v) {
                va[v] = tileA[kk][gl_LocalInvocationID.y * VM + v];
            }
            for (uint v = 0; v < V; ++v) {
                vb[v] = tileB[kk][gl_LocalInvocationID.x * V + v];
            }
            for (uint v = 0; v < VM; ++v) {
                for (uint w = 0; w < V; ++w) {
                    acc[v * 4 + 0][w] += va[v].x * vb[w];
                    acc[v * 4 + 1][w] += va[v].y * vb[w];
                    acc[v * 4 + 2][w] += va[v].z * vb[w];
                    acc[v * 4 + 3][w] += va[v].w * vb[w];
                }
            }
        }
        barrier();
    }
    for (uint i = 0; i < BLOCK_M; ++i) {
        const uint row = row0 + gl_LocalInvocationID.y * BLOCK_M + i;
        for (uint j = 0; j < VKFACE_GEMM_BLOCK; ++j) {
            const uint col = col0 + gl_LocalInvocationID.x * VKFACE_GEMM_BLOCK + j;
            if (row >= p.m || col >= p.n) {
                continue;
            }
            const uint at = indexC(row, col);
            float v = acc[i][j / 4][j % 4];
            if (ACCUMULATE) {
                v += c[at];
            }
            if (BIAS_MODE == VKFACE_GEMM_BIAS_PER_COLUMN) {
                v += bias[p.biasOffset + col];
            } else if (BIAS_MODE == VKFACE_GEMM_BIAS_PER_ROW) {
                v += bias[p.biasOffset + row];
            }
            if (RELU) {
                v = v > 0.0 ? v : (isnan(v) ? v : 0.0);
            }
            c[at] = v;
        }
    }
}
