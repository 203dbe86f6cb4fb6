#version 460
// The fully connected layer's gradients as products whose right operand's rows are contiguous:
//   C[r][c] (+)= sum over k of A(r, k) B[k][c]
// the weight gradient dW[o][i] = sum_n dy[n][o] x[n][i] (r = o, k = n: A's rows are dy's columns, A_KCONTIG
// false) and the input gradient dx[n][i] = sum_o dy[n][o] W[o][i] (r = n, k = o: A is dy, A_KCONTIG).
// Each invocation owns R_BLOCK rows x C_VEC4 vec4s of columns of C and walks k four at a time: R_BLOCK vec4s of A
// and 4 x C_VEC4 vec4s of B feed 16 x R_BLOCK x C_VEC4 multiply-adds into registers (no shared memory, no
// barriers). Every offset and stride is a whole number of vec4s, k a multiple of 4 and the columns too (the op
// checks; other shapes take the matrix product, gemm.comp).
// Bindings: 0 A, 1 B as RGBA32F uniform texel buffers; 2 C (vec4s; read too with p.accumulate).
// Dispatch: x over ceil(rows / R_BLOCK) * ceil(cols / (4 C_VEC4)) invocations (folded into y).
#extension GL_EXT_control_flow_attributes : require
#include "training.h"
#include "common.glsl"

layout(local_size_x_id = 3) in;

VKFACE_FC_BACKWARD_CONSTANTS(VKFACE_SPEC_DECLARE) // kernels/training.h

layout(binding = 0) uniform samplerBuffer aTexels;
layout(binding = 1) uniform samplerBuffer bTexels;
layout(std430, binding = 2) buffer MatC { vec4 c[]; };
layout(push_constant) uniform Push { FcBackwardParams p; };

void main() {
    const uint item = linearGroup() * WG_SIZE + gl_LocalInvocationID.x;
    const uint colBlocks = (p.cols / 4 + C_VEC4 - 1) / C_VEC4;
    const uint rb = item / colBlocks, cb = item % colBlocks;
    if (rb * R_BLOCK >= p.rows) {
        return;
    }
    const uint r0 = rb * R_BLOCK, c0 = cb * C_VEC4; // c0 in vec4s
    const uint colVec4s = p.cols / 4;
    vec4 acc[R_BLOCK][C_VEC4];
    for (uint r = 0; r < R_BLOCK; ++r) {
        for (uint v = 0; v < C_VEC4; ++v) {
            acc[r][v] = vec4(0.0);
        }
    }
    // Rows and columns past the edges are read clamped (and not written): the loops stay uniform.
    const uint aBase = p.aOffset / 4, bBase = p.bOffset / 4, aStride = p.aStride / 4, bStride = p.bStride / 4;
    for (uint k = 0; k < p.k; k += 4) {
        float a[R_BLOCK][4];
        if (A_KCONTIG) {
            [[unroll]] for (uint r = 0; r < R_BLOCK; ++r) {
                const vec4 t = texelFetch(aTexels, int(aBase + min(r0 + r, p.rows - 1) * aStride + k / 4));
                a[r][0] = t.x;
                a[r][1] = t.y;
                a[r][2] = t.z;
                a[r][3] = t.w;
            }
        } else {
            [[unroll]] for (uint kk = 0; kk < 4; ++kk) {
                [[unroll]] for (uint rv = 0; rv < R_BLOCK / 4; ++rv) {
                    const uint at = min(r0 / 4 + rv, (p.rows - 1) / 4);
                    const vec4 t = texelFetch(aTexels, int(aBase + (k + kk) * aStride + at));
                    a[rv * 4 + 0][kk] = t.x;
                    a[rv * 4 + 1][kk] = t.y;
                    a[rv * 4 + 2][kk] = t.z;
                    a[rv * 4 + 3][kk] = t.w;
                }
            }
        }
        vec4 b[4][C_VEC4];
        [[unroll]] for (uint kk = 0; kk < 4; ++kk) {
            [[unroll]] for (uint v = 0; v < C_VEC4; ++v) {
                b[kk][v] = texelFetch(bTexels, int(bBase + (k + kk) * bStride + min(c0 + v, colVec4s - 1)));
            }
        }
        [[unroll]] for (uint kk = 0; kk < 4; ++kk) {
            [[unroll]] for (uint r = 0; r < R_BLOCK; ++r) {
                [[unroll]] for (uint v = 0; v < C_VEC4; ++v) {
                    acc[r][v] = fma(vec4(a[r][kk]), b[kk][v], acc[r][v]);
                }
            }
        }
    }
    const uint cBase = p.cOffset / 4, cStride = p.cStride / 4;
    for (uint r = 0; r < R_BLOCK; ++r) {
        for (uint v = 0; v < C_VEC4; ++v) {
            if (r0 + r < p.rows && c0 + v < colVec4s) {
                const uint at = cBase + (r0 + r) * cStride + c0 + v;
                c[at] = p.accumulate != 0 ? c[at] + acc[r][v] : acc[r][v];
            }
        }
    }
}
