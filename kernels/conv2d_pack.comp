#version 460
// Packs one weight set of a convolution from device tensors into conv2d.comp's layout (fp32), as Conv2d::upload
// does on the host, for weights that change on the device (training). Each invocation writes one 32-bit word:
// words [0, WEIGHT_WORDS) of the set's packed weights ([groups][C_IN][K_H][K_W * OC_VEC4] vec4s of four output
// channels, [kw][v] order, channels past C_OUT zero), then the set's PADDED_OUT bias values (zero past C_OUT, or
// all zero without HAS_BIAS).
// Source weights: OIHW (C_OUT x C_IN x K_H x K_W). LAYOUT (VKFACE_CONV2D_PACK_*): packed as they are; packed
// FLIPPED, as those of the convolution whose input gradient this one computes, (C_IN x C_OUT x K_H x K_W) read
// transposed and turned by 180 degrees, W'[o][i][kh][kw] = W[i][o][K_H - 1 - kh][K_W - 1 - kw]; or PLAIN, copied
// as they are (OIHW, for the matrix product's strided input gradient; no bias, PADDED_OUT is 0).
// Bindings: 0 source weights, 1 source bias (a placeholder without HAS_BIAS), 2 packed weights, 3 packed bias.
// Dispatch: x over WEIGHT_WORDS + PADDED_OUT words (folded into y).
#include "training.h"
#include "common.glsl"

layout(local_size_x = VKFACE_WG_TRAIN) in;

VKFACE_CONV2D_PACK_CONSTANTS(VKFACE_SPEC_DECLARE) // kernels/training.h

layout(std430, binding = 0) readonly buffer Weights { float w[]; };
layout(std430, binding = 1) readonly buffer Bias { float b[]; };
layout(std430, binding = 2) writeonly buffer Packed { float packed[]; };
layout(std430, binding = 3) writeonly buffer PackedBias { float packedBias[]; };
layout(push_constant) uniform Push { Conv2dPackParams p; };

const uint ROW_FLOATS = K_W * OC_VEC4 * 4;
const uint WEIGHT_WORDS = LAYOUT == VKFACE_CONV2D_PACK_PLAIN ? C_OUT * C_IN * K_H * K_W
                                                             : (PADDED_OUT / (4 * OC_VEC4)) * C_IN * K_H * ROW_FLOATS;

void main() {
    const uint i = linearGroup() * VKFACE_WG_TRAIN + gl_LocalInvocationID.x;
    if (i >= WEIGHT_WORDS) {
        const uint o = i - WEIGHT_WORDS;
        if (o < PADDED_OUT) {
            packedBias[p.biasOut + o] = HAS_BIAS && o < C_OUT ? b[p.biasIn + o] : 0.0;
        }
        return;
    }
    if (LAYOUT == VKFACE_CONV2D_PACK_PLAIN) {
        packed[p.weightsOut + i] = w[p.weightsIn + i];
        return;
    }
    const uint channel = i % 4, f = (i / 4) % (K_W * OC_VEC4);
    const uint kh = (i / ROW_FLOATS) % K_H, ci = (i / (ROW_FLOATS * K_H)) % C_IN;
    const uint g = i / (ROW_FLOATS * K_H * C_IN);
    const uint kw = f / OC_VEC4, v = f % OC_VEC4;
    const uint o = (g * OC_VEC4 + v) * 4 + channel;
    float value = 0.0;
    if (o < C_OUT) {
        const uint at = LAYOUT == VKFACE_CONV2D_PACK_FLIPPED ? ((ci * C_OUT + o) * K_H + (K_H - 1 - kh)) * K_W + (K_W - 1 - kw)
                                                            : ((o * C_IN + ci) * K_H + kh) * K_W + kw;
        value = w[p.weightsIn + at];
    }
    packed[p.weightsOut + i] = value;
}
