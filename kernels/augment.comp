#version 460
// Data augmentation (engine/ops/augment.hpp): stored 8-bit frames -> NCHW float network inputs, one item per
// z workgroup. Per output pixel: its centre mapped into the stored frame by the item's similarity transform,
// clamped into the item's clip rect, filtered with a triangle of the item's half-widths along the output axes
// (turned by the item's rotation) over the frame pixels of the clip rect in its bounding box, normalised by the
// weights' sum; then (value / 255 - 0.5) * contrast + 0.5 + brightness + noise * augmentNoise, clamped to [0, 1].
// Bindings: 0 the frames as 32-bit words (FRAME_W x FRAME_H x CHANNELS bytes each, back to back), 1 the items
// (AugmentItem), 2 and 3 the outputs: items [0, batch) write output 0, [batch, 2 batch) output 1, 4 the frames
// as R32_UINT texels, read instead of binding 0 with TEXEL_FRAMES (CPU drivers fetch texels with vector gathers
// but load storage buffers lane by lane: a colour tap takes two fetches instead of three loads).
// Dispatch: x (folded into y) over OUT_W * OUT_H pixels, z over the items; one invocation writes every channel
// of its pixel.
#include "training.h"
#include "common.glsl"

layout(local_size_x = VKFACE_WG_TRAIN) in;

VKFACE_AUGMENT_CONSTANTS(VKFACE_SPEC_DECLARE) // kernels/training.h

layout(std430, binding = 0) readonly buffer Frames { uint words[]; };
layout(std430, binding = 1) readonly buffer Items { AugmentItem items[]; };
layout(std430, binding = 2) writeonly buffer Output0 { float dst0[]; };
layout(std430, binding = 3) writeonly buffer Output1 { float dst1[]; };
layout(binding = 4) uniform usamplerBuffer frameWords;
layout(push_constant) uniform Push { AugmentPush p; };

const uint FRAME_BYTES = FRAME_W * FRAME_H * CHANNELS;

uint byteAt(uint address) {
    return (words[address >> 2] >> ((address & 3u) * 8u)) & 0xffu;
}

vec3 pixel(uint base, int x, int y) {
    const uint a = base + (uint(y) * FRAME_W + uint(x)) * CHANNELS;
    if (TEXEL_FRAMES) {
        // The pixel's bytes from the word holding its first and, for colour, the next one.
        const uint shift = (a & 3u) * 8u;
        const uint lo = texelFetch(frameWords, int(a >> 2)).x;
        if (CHANNELS == 1) {
            return vec3(float((lo >> shift) & 0xffu));
        }
        const uint hi = texelFetch(frameWords, min(int(a >> 2) + 1, textureSize(frameWords) - 1)).x;
        const uint v = shift == 0u ? lo : ((lo >> shift) | (hi << (32u - shift)));
        return vec3(float(v & 0xffu), float((v >> 8) & 0xffu), float((v >> 16) & 0xffu));
    }
    if (CHANNELS == 1) {
        return vec3(float(byteAt(a)));
    }
    return vec3(float(byteAt(a)), float(byteAt(a + 1u)), float(byteAt(a + 2u)));
}

void main() {
    const uint i = linearGroup() * VKFACE_WG_TRAIN + gl_LocalInvocationID.x;
    if (i >= OUT_W * OUT_H) {
        return;
    }
    const uint item = gl_WorkGroupID.z;
    const AugmentItem it = items[item];
    const uint ox = i % OUT_W, oy = i / OUT_W;
    const vec2 o = vec2(float(ox) + 0.5, float(oy) + 0.5);
    const vec2 lo = vec2(it.clipX0, it.clipY0), hi = vec2(it.clipX1, it.clipY1);
    // Pixel-index coordinates (pixel k's centre at k), as Preprocess's sample centres.
    const vec2 c = clamp(vec2(it.m00 * o.x + it.m01 * o.y + it.m02, it.m10 * o.x + it.m11 * o.y + it.m12) - 0.5, lo,
                         hi);
    const int x0 = max(int(floor(c.x - it.extentX)) + 1, int(lo.x));
    const int x1 = min(int(ceil(c.x + it.extentX)) - 1, int(hi.x));
    const int y0 = max(int(floor(c.y - it.extentY)) + 1, int(lo.y));
    const int y1 = min(int(ceil(c.y + it.extentY)) - 1, int(hi.y));
    const uint base = it.frame * FRAME_BYTES;
    vec3 sum = vec3(0.0);
    float total = 0.0;
    for (int y = y0; y <= y1; ++y) {
        const float dy = float(y) - c.y;
        for (int x = x0; x <= x1; ++x) {
            const float dx = float(x) - c.x;
            // The tap's offset along the output axes (R^T d).
            const float u = it.cosR * dx + it.sinR * dy;
            const float v = it.cosR * dy - it.sinR * dx;
            const float w = max(0.0, 1.0 - abs(u) * it.invSupportX) * max(0.0, 1.0 - abs(v) * it.invSupportY);
            if (w > 0.0) {
                sum += w * pixel(base, x, y);
                total += w;
            }
        }
    }
    // The nearest pixel to the (clamped) centre always weighs more than 0.
    const vec3 value = sum / (total * 255.0);

    const uint plane = OUT_W * OUT_H;
    const bool second = item >= p.batch;
    const uint n = second ? item - p.batch : item;
    const uint at = (second ? p.outOffset1 + n * p.outBatchStride1 : p.outOffset0 + n * p.outBatchStride0) + i;
    for (uint k = 0u; k < CHANNELS; ++k) {
        const float noise = it.noise == 0.0 ? 0.0 : it.noise * augmentNoise(it.seed, k * plane + i);
        const float result = clamp((value[k] - 0.5) * it.contrast + 0.5 + it.brightness + noise, 0.0, 1.0);
        if (second) {
            dst1[at + k * plane] = result;
        } else {
            dst0[at + k * plane] = result;
        }
    }
}
