#version 460
// Matrix product for training, C = A B (+ C) (+ bias) (ReLU), with operands addressed as dense matrices or
// gathered from NCHW tensors (training.h, VKFACE_GEMM_*), so that one tiled kernel serves a fully connected
// layer's forward and both gradients, and a convolution's weight and input gradients (as im2col products
// whose patches are gathered on the fly, never stored).
// Bindings: 0 A, 1 B, 2 bias (a placeholder when BIAS_MODE is none), 3 C (read too when ACCUMULATE).
// Dispatch: x = ceil(N / GEMM_TILE_N), y = ceil(M / (GEMM_LANES_Y * BLOCK_M)); a workgroup of GEMM_LANES_X x
// GEMM_LANES_Y invocations computes one tile, each invocation a BLOCK_M x GEMM_BLOCK block of it.
#include "training.h"

layout(local_size_x = VKFACE_GEMM_LANES_X, local_size_y = VKFACE_GEMM_LANES_Y) in;

layout(constant_id = 0) const uint A_MODE = VKFACE_GEMM_DENSE;
layout(constant_id = 1) const uint B_MODE = VKFACE_GEMM_DENSE;
layout(constant_id = 2) const uint C_MODE = VKFACE_GEMM_DENSE;
layout(constant_id = 3) const uint BIAS_MODE = VKFACE_GEMM_BIAS_NONE;
layout(constant_id = 4) const bool RELU = false;
layout(constant_id = 5) const bool ACCUMULATE = false;
// The convolution's geometry, for the gathered modes.
layout(constant_id = 6) const uint CIN = 1;
layout(constant_id = 7) const uint H_IN = 1;
layout(constant_id = 8) const uint W_IN = 1;
layout(constant_id = 9) const uint H_OUT = 1;
layout(constant_id = 10) const uint W_OUT = 1;
layout(constant_id = 11) const uint K_H = 1;
layout(constant_id = 12) const uint K_W = 1;
layout(constant_id = 13) const uint STRIDE_H = 1;
layout(constant_id = 14) const uint STRIDE_W = 1;
layout(constant_id = 15) const int PAD_TOP = 0;
layout(constant_id = 16) const int PAD_LEFT = 0;
// Pixels per channel of A and C in the CHANNELS mode.
layout(constant_id = 17) const uint A_PLANE = 1;
layout(constant_id = 18) const uint C_PLANE = 1;
// Rows per invocation: 4 or VKFACE_GEMM_BLOCK (a product with few rows, a convolution's channels, wastes less
// of a smaller tile).
layout(constant_id = 19) const uint BLOCK_M = VKFACE_GEMM_BLOCK;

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

// X[n][ci][y][x] of the convolution's input for patch row (ci, kh, kw) and output position p = (n, oy, ox).
float inputPatch(uint q, uint pos) {
    const uint ci = q / (K_H * K_W);
    const uint kh = (q / K_W) % K_H;
    const uint kw = q % K_W;
    const uint n = pos / (H_OUT * W_OUT);
    const uint oy = (pos / W_OUT) % H_OUT;
    const uint ox = pos % W_OUT;
    const int y = int(oy * STRIDE_H + kh) - PAD_TOP;
    const int x = int(ox * STRIDE_W + kw) - PAD_LEFT;
    if (y < 0 || y >= int(H_IN) || x < 0 || x >= int(W_IN)) {
        return 0.0;
    }
    return b[p.bOffset + n * p.bRowStride + ci * H_IN * W_IN + uint(y) * W_IN + uint(x)];
}

// dY[n][co][oy][ox] for gradient row (co, kh, kw) and input position pos = (n, y, x).
float gradPatch(uint k, uint pos) {
    const uint co = k / (K_H * K_W);
    const uint kh = (k / K_W) % K_H;
    const uint kw = k % K_W;
    const uint n = pos / (H_IN * W_IN);
    const int ty = int((pos / W_IN) % H_IN) + PAD_TOP - int(kh);
    const int tx = int(pos % W_IN) + PAD_LEFT - int(kw);
    if (ty < 0 || tx < 0 || uint(ty) % STRIDE_H != 0 || uint(tx) % STRIDE_W != 0) {
        return 0.0;
    }
    const uint oy = uint(ty) / STRIDE_H, ox = uint(tx) / STRIDE_W;
    if (oy >= H_OUT || ox >= W_OUT) {
        return 0.0;
    }
    return b[p.bOffset + n * p.bRowStride + co * H_OUT * W_OUT + oy * W_OUT + ox];
}

float loadA(uint row, uint k) {
    if (row >= p.m || k >= p.k) {
        return 0.0;
    }
    if (A_MODE == VKFACE_GEMM_CHANNELS) {
        return a[p.aOffset + (k / A_PLANE) * p.aRowStride + row * A_PLANE + k % A_PLANE];
    }
    if (A_MODE == VKFACE_GEMM_WEIGHTS_T) {
        const uint taps = K_H * K_W;
        return a[p.aOffset + (k / taps) * CIN * taps + row * taps + k % taps];
    }
    return a[p.aOffset + row * p.aRowStride + k * p.aColStride];
}

float loadB(uint k, uint col) {
    if (k >= p.k || col >= p.n) {
        return 0.0;
    }
    if (B_MODE == VKFACE_GEMM_PATCHES) {
        return inputPatch(k, col);
    }
    if (B_MODE == VKFACE_GEMM_PATCHES_T) {
        return inputPatch(col, k);
    }
    if (B_MODE == VKFACE_GEMM_GRAD_PATCHES) {
        return gradPatch(k, col);
    }
    return b[p.bOffset + k * p.bRowStride + col * p.bColStride];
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
    for (uint k0 = 0; k0 < p.k; k0 += TILE_K) {
        // Each lane fills TILE_K * TILE_M / LANES elements of each tile; consecutive lanes take consecutive
        // k of A (contiguous in a row-major input) and consecutive columns of B.
        for (uint e = lane; e < TILE_K * TILE_M; e += LANES) {
            const uint kk = e % TILE_K, mm = e / TILE_K;
            tileA[kk][mm / 4][mm % 4] = loadA(row0 + mm, k0 + kk);
        }
        for (uint e = lane; e < TILE_K * TILE_N; e += LANES) {
            const uint nn = e % TILE_N, kk = e / TILE_N;
            tileB[kk][nn / 4][nn % 4] = loadB(k0 + kk, col0 + nn);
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
