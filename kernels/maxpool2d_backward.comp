#version 460
// Gradient of 2-D max pooling (maxpool2d.comp's geometry): each input element receives the output gradient
// of every window whose maximum it is. The argmax is recomputed from the forward's input with the forward's
// own rule (the first maximum in row-major window order wins; a NaN wins), so nothing is stored between the
// passes; with windows no larger than the stride each input is in at most one window.
// TILED (windows that tile the input): one invocation per cell of the input's grid of stride-sized cells, which
// reads its window once, finds the argmax and writes the cell's gradients (zero past the windows, in floor mode).
// RELU_INPUT: the gradient is also zero where x <= 0 (the ReLU before the pool, fused).
// TEXEL_INPUT: x and dy are read through R32F uniform texel buffers (bindings 3, 4), which a CPU driver gathers
// in vectors, where storage-buffer loads go a lane at a time; the storage bindings are then left unread.
// Bindings: 0 x (the forward's input), 1 dy, 2 dx (NCHW), 3 x, 4 dy as texels. Dispatch: x/y fold over
// C*H_IN*W_IN (TILED: over C * ceil(H_IN / STRIDE_H) * ceil(W_IN / STRIDE_W) cells), z = batch.
#include "training.h"
#include "common.glsl"

layout(local_size_x = VKFACE_WG_TRAIN) in;

VKFACE_MAXPOOL2D_CONSTANTS(VKFACE_SPEC_DECLARE) // the forward pass's geometry (kernels/config.h)
VKFACE_MAXPOOL2D_BACKWARD_CONSTANTS(VKFACE_SPEC_DECLARE) // kernels/training.h

const uint CELLS_H = (H_IN + STRIDE_H - 1) / STRIDE_H, CELLS_W = (W_IN + STRIDE_W - 1) / STRIDE_W;
const uint CELL = STRIDE_H * STRIDE_W;

layout(std430, binding = 0) readonly buffer Input { float x[]; };
layout(std430, binding = 1) readonly buffer GradOut { float dy[]; };
layout(std430, binding = 2) writeonly buffer GradIn { float dx[]; };
layout(binding = 3) uniform samplerBuffer xTexels;
layout(binding = 4) uniform samplerBuffer dyTexels;
layout(push_constant) uniform Push { MaxPoolBackwardParams p; };

float xAt(uint i) {
    return TEXEL_INPUT ? texelFetch(xTexels, int(i)).x : x[i];
}

float dyAt(uint i) {
    return TEXEL_INPUT ? texelFetch(dyTexels, int(i)).x : dy[i];
}

// The flat index (iy * W_IN + ix) of window (oy, ox)'s maximum.
uint argmaxOf(uint base, uint oy, uint ox) {
    float m = -1.0 / 0.0;
    uint arg = 0xffffffffu;
    for (uint kh = 0; kh < K_H; ++kh) {
        const int iy = int(oy * STRIDE_H + kh * DIL_H) - PAD_TOP;
        if (iy < 0 || iy >= int(H_IN)) {
            continue;
        }
        for (uint kw = 0; kw < K_W; ++kw) {
            const int ix = int(ox * STRIDE_W + kw * DIL_W) - PAD_LEFT;
            if (ix < 0 || ix >= int(W_IN)) {
                continue;
            }
            const uint at = uint(iy) * W_IN + uint(ix);
            const float v = xAt(base + at);
            if (v > m || isnan(v) || arg == 0xffffffffu) {
                m = v;
                arg = at;
            }
        }
    }
    return arg;
}

// The window is the cell (kernel = stride, no padding or dilation): its values are read once, the argmax taken
// in the forward's order, and the ReLU's test made on the same values.
void tiledCell(uint i, uint n) {
    const uint c = i / (CELLS_H * CELLS_W);
    const uint cy = (i / CELLS_W) % CELLS_H, cx = i % CELLS_W;
    const uint base = p.xOffset + n * p.xBatchStride + c * H_IN * W_IN;
    const bool window = cy < H_OUT && cx < W_OUT;
    float v[CELL];
    float m = -1.0 / 0.0;
    uint arg = CELL;
    for (uint j = 0; j < CELL; ++j) {
        const uint iy = cy * STRIDE_H + j / STRIDE_W, ix = cx * STRIDE_W + j % STRIDE_W;
        v[j] = 0.0;
        if (iy < H_IN && ix < W_IN) {
            v[j] = xAt(base + iy * W_IN + ix);
            if (v[j] > m || isnan(v[j]) || arg == CELL) {
                m = v[j];
                arg = j;
            }
        }
    }
    const float g = window ? dyAt(p.dyOffset + n * p.dyBatchStride + c * H_OUT * W_OUT + cy * W_OUT + cx) : 0.0;
    const uint outBase = p.dxOffset + n * p.dxBatchStride + c * H_IN * W_IN;
    for (uint j = 0; j < CELL; ++j) {
        const uint iy = cy * STRIDE_H + j / STRIDE_W, ix = cx * STRIDE_W + j % STRIDE_W;
        if (iy < H_IN && ix < W_IN) {
            const bool passes = window && j == arg && (!RELU_INPUT || v[j] > 0.0);
            dx[outBase + iy * W_IN + ix] = passes ? g : 0.0;
        }
    }
}

void main() {
    const uint i = linearGroup() * VKFACE_WG_TRAIN + gl_LocalInvocationID.x;
    const uint n = gl_WorkGroupID.z;
    if (TILED) {
        if (i < CHANNELS * CELLS_H * CELLS_W && n < p.batch) {
            tiledCell(i, n);
        }
        return;
    }
    if (i >= CHANNELS * H_IN * W_IN || n >= p.batch) {
        return;
    }
    const uint c = i / (H_IN * W_IN);
    const uint at = i % (H_IN * W_IN);
    const int iy = int(at / W_IN), ix = int(at % W_IN);
    const uint base = p.xOffset + n * p.xBatchStride + c * H_IN * W_IN;
    const uint gradBase = p.dyOffset + n * p.dyBatchStride + c * H_OUT * W_OUT;
    float g = 0.0;
    for (uint kh = 0; kh < K_H; ++kh) {
        const int ty = iy + PAD_TOP - int(kh * DIL_H);
        if (ty < 0 || uint(ty) % STRIDE_H != 0 || uint(ty) / STRIDE_H >= H_OUT) {
            continue;
        }
        for (uint kw = 0; kw < K_W; ++kw) {
            const int tx = ix + PAD_LEFT - int(kw * DIL_W);
            if (tx < 0 || uint(tx) % STRIDE_W != 0 || uint(tx) / STRIDE_W >= W_OUT) {
                continue;
            }
            const uint oy = uint(ty) / STRIDE_H, ox = uint(tx) / STRIDE_W;
            if (argmaxOf(base, oy, ox) == at) {
                g += dyAt(gradBase + oy * W_OUT + ox);
            }
        }
    }
    if (RELU_INPUT && !(xAt(base + at) > 0.0)) {
        g = 0.0;
    }
    dx[p.dxOffset + n * p.dxBatchStride + i] = g;
}
