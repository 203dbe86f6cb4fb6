#version 460
// 2-D max pooling as ONNX MaxPool: kernel, stride, dilation, padding (padded positions never win), the
// output size (floor or ceil mode) chosen by the host. A NaN anywhere in a window makes that output NaN.
// Bindings: 0 input NCHW, 1 output NCHW. Dispatch: x/y fold over C*Hout*Wout, z = batch.
#include "config.h"
#include "common.glsl"

layout(local_size_x = VKFACE_WG_MAXPOOL2D) in;

VKFACE_MAXPOOL2D_CONSTANTS(VKFACE_SPEC_DECLARE) // kernels/config.h

layout(std430, binding = 0) readonly buffer Input { float src[]; };
layout(std430, binding = 1) writeonly buffer Output { float dst[]; };
layout(push_constant) uniform Push { MaxPool2dParams p; };

void main() {
    const uint i = linearGroup() * VKFACE_WG_MAXPOOL2D + gl_LocalInvocationID.x;
    const uint n = gl_WorkGroupID.z;
    if (i >= CHANNELS * H_OUT * W_OUT || n >= p.batch) {
        return;
    }
    const uint c = i / (H_OUT * W_OUT);
    const uint oy = (i / W_OUT) % H_OUT;
    const uint ox = i % W_OUT;
    const uint base = p.inOffset + n * p.inBatchStride + c * H_IN * W_IN;
    float m = -1.0 / 0.0;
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
            const float v = src[base + uint(iy) * W_IN + uint(ix)];
            m = (v > m || isnan(v)) ? v : m;
        }
    }
    dst[p.outOffset + n * p.outBatchStride + i] = m;
}
