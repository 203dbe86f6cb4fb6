#version 460
// Camera frame -> network input: 8-bit gray or colour pixels, cropped to a rectangle, resized bilinearly to
// OUT_W x OUT_H (pixel centres aligned as OpenCV's INTER_LINEAR and PyTorch's align_corners=false; samples
// clamped to the crop), then normalised, out = (value / 255 - mean[c]) * invStd[c], as planar float (NCHW).
// With ANTIALIAS, a downscale uses a triangle filter widened by the scale factor (as PIL's bilinear), so a
// 640-pixel row shrunk to 65 averages every input pixel instead of skipping nine in ten.
// Bindings: 0 the frame as 32-bit words (bytes in memory order), 1 output, 2 the frame's bytes as an R8_UINT
// uniform texel buffer, read instead of binding 0 when TEXEL_FRAME (CPU drivers fetch texels with vector
// gathers but load storage buffers lane by lane; p.frameByteOffset then counts from the view's start),
// 3 and 4 the filtered rows of two passes (below), 5 the frame as words, 6 as 16-byte texels (below).
// Colour outputs are RGB; a gray output from colour input is BT.601 luma.
// The antialiased filter is separable, and a downscale can run it in two passes (PASS, set by the host): PASS 1
// filters each crop row across into binding 3 (OUT_W RGB values per row, as vec4), PASS 2 filters those rows
// down into the output, reading them through binding 4 (an RGBA32F view of the same buffer). A 640x480 crop
// shrunk to 65x58 then takes about half the taps of the one pass (PASS 0), which sums every tap of each output.
// Dispatch: x/y fold over OUT_W*OUT_H (PASS 1: OUT_W*cropHeight); one invocation writes every channel of
// its pixel.
#extension GL_EXT_control_flow_attributes : require
#include "config.h"
#include "common.glsl"

layout(local_size_x = VKFACE_WG_PREPROCESS) in;

VKFACE_PREPROCESS_CONSTANTS(VKFACE_SPEC_DECLARE) // kernels/config.h

layout(std430, binding = 0) readonly buffer Frame { uint words[]; };
layout(std430, binding = 1) writeonly buffer Output { float dst[]; };
layout(binding = 2) uniform usamplerBuffer frameTexels;
layout(std430, binding = 3) writeonly buffer Rows { vec4 rows[]; };
layout(binding = 4) uniform samplerBuffer rowTexels;
// With TEXEL_FRAME, the frame as R32_UINT texels too (p.frameWordsOffset: the frame's first byte in it): PASS 1
// reads a row of colour pixels through a sliding pair of words, one fetch per pixel instead of one per byte.
layout(binding = 5) uniform usamplerBuffer frameWords;
// With QUAD_FRAME (PASS 1 with its taps unrolled), the frame as RGBA32UI texels instead (p.frameWordsOffset: the
// frame's first byte in this view): an output's ROW_TAPS pixels are fetched 16 bytes at a time before any
// arithmetic, then moved into place by the window's offset in the first texel. On lavapipe a fetch is an
// out-of-line call that saves and restores the registers live across it, so the paper's 640-pixel rows take 5
// fetches per output instead of 23.
layout(binding = 6) uniform usamplerBuffer frameQuads;
layout(push_constant) uniform Push { PreprocessParams p; };

const uint BYTES_PER_PIXEL = FORMAT == VKFACE_PIXELS_GRAY8 ? 1 : ((FORMAT == VKFACE_PIXELS_RGB8 || FORMAT == VKFACE_PIXELS_BGR8) ? 3 : 4);
const bool BGR_ORDER = FORMAT == VKFACE_PIXELS_BGR8 || FORMAT == VKFACE_PIXELS_BGRA8;

uint byteAt(uint address) {
    if (TEXEL_FRAME) {
        return texelFetch(frameTexels, int(address)).x;
    }
    return (words[address >> 2] >> ((address & 3u) * 8u)) & 0xffu;
}

// The pixel at integer (x, y) of the frame, as RGB in [0, 255] (gray repeated).
vec3 pixel(uint x, uint y) {
    const uint a = p.frameByteOffset + y * p.frameRowBytes + x * BYTES_PER_PIXEL;
    if (BYTES_PER_PIXEL == 1) {
        return vec3(float(byteAt(a)));
    }
    const vec3 c = vec3(float(byteAt(a)), float(byteAt(a + 1)), float(byteAt(a + 2)));
    return BGR_ORDER ? c.bgr : c;
}

// Taps of a 1-D resampling at output coordinate `o`: first source index and weights, clamped to [lo, hi].
// Bilinear: two taps. Antialiased: a triangle of half-width `support` source pixels.
void sampleAxis(float o, float scale, float cropBegin, uint lo, uint hi, out int first, out int last, out float center,
                out float support) {
    center = cropBegin + (o + 0.5) * scale - 0.5;
    support = (ANTIALIAS && scale > 1.0) ? scale : 1.0;
    first = int(floor(center - support)) + 1;
    last = int(ceil(center + support)) - 1;
    first = clamp(first, int(lo), int(hi));
    last = clamp(last, int(lo), int(hi));
}

// Colour (the low three bytes of `v`, in memory order) as RGB in [0, 255].
vec3 colourOf(uint v) {
    const vec3 c = vec3(float(v & 0xffu), float((v >> 8) & 0xffu), float((v >> 16) & 0xffu));
    return BGR_ORDER ? c.bgr : c;
}

// One tap of the row filter at source column col, written once for the looped and the unrolled form; a tap past
// fx1 (unrolled) weighs 0. Through words: lo and hi hold the pixel at byte a, and move on by one pixel.
#define ROW_TAP_WORDS(col)                                                                           \
{                                                                                                    \
    const uint shift = (a & 3u) * 8u;                                                                \
    const uint v = shift == 0u ? lo : ((lo >> shift) | (hi << (32u - shift)));                       \
    const float w = (col) <= fx1 ? max(0.0, 1.0 - abs(float(col) - cx) * invX) : 0.0;                \
    sum += w * colourOf(v);                                                                          \
    total += w;                                                                                      \
    a += BYTES_PER_PIXEL;                                                                            \
    const bool step = (a >> 2) != wi;                                                                \
    wi = a >> 2;                                                                                     \
    const uint next = texelFetch(frameWords, min(int(wi) + 1, last)).x;                              \
    lo = step ? hi : lo;                                                                             \
    hi = step ? next : hi;                                                                           \
}
// Through pixel(): the column clamped into the crop.
#define ROW_TAP_PIXEL(col)                                                                           \
{                                                                                                    \
    const float w = (col) <= fx1 ? max(0.0, 1.0 - abs(float(col) - cx) * invX) : 0.0;                \
    sum += w * pixel(uint(min(col, fx1)), p.cropY + r);                                              \
    total += w;                                                                                      \
}

// PASS 1: crop row r filtered across at output column ox, normalised by its weights.
void filterRow() {
    const uint i = linearGroup() * VKFACE_WG_PREPROCESS + gl_LocalInvocationID.x;
    if (i >= OUT_W * p.cropHeight) {
        return;
    }
    const uint ox = i % OUT_W;
    const uint r = i / OUT_W;
    int fx0, fx1;
    float cx, supportX;
    sampleAxis(float(ox), float(p.cropWidth) / float(OUT_W), float(p.cropX), p.cropX, p.cropX + p.cropWidth - 1u, fx0,
               fx1, cx, supportX);
    const float invX = 1.0 / supportX;
    vec3 sum = vec3(0.0);
    float total = 0.0;
    if (QUAD_FRAME && ROW_TAPS > 0) {
        // The taps' bytes as a stream of words starting at byte a: window word j is word m + j of the fetched
        // texels (m: a's word in the first), shifted down by a's byte in its word and topped up from the next.
        // (At least one: an array of none is not valid SPIR-V in the pipelines that take the other paths.)
        const uint SPAN_WORDS = ROW_TAPS > 0 ? (ROW_TAPS * BYTES_PER_PIXEL + 3) / 4 : 1;
        const uint WINDOW_WORDS = SPAN_WORDS + 1;
        const uint QUADS = (WINDOW_WORDS + 3 + 3) / 4;
        const uint a = p.frameWordsOffset + (p.cropY + r) * p.frameRowBytes + uint(fx0) * BYTES_PER_PIXEL;
        const int last = textureSize(frameQuads) - 1;
        uvec4 q[QUADS];
        [[unroll]] for (uint i = 0; i < QUADS; ++i) {
            q[i] = texelFetch(frameQuads, min(int(a >> 4) + int(i), last));
        }
        const uint m = (a >> 2) & 3u;
        uint window[WINDOW_WORDS];
        [[unroll]] for (uint j = 0; j < WINDOW_WORDS; ++j) {
            const uint w0 = q[j / 4][j % 4], w1 = q[(j + 1) / 4][(j + 1) % 4];
            const uint w2 = q[(j + 2) / 4][(j + 2) % 4], w3 = q[(j + 3) / 4][(j + 3) % 4];
            window[j] = m == 0u ? w0 : (m == 1u ? w1 : (m == 2u ? w2 : w3));
        }
        const uint shift = (a & 3u) * 8u;
        uint stream[SPAN_WORDS];
        [[unroll]] for (uint j = 0; j < SPAN_WORDS; ++j) {
            stream[j] = shift == 0u ? window[j] : ((window[j] >> shift) | (window[j + 1] << (32u - shift)));
        }
        [[unroll]] for (uint t = 0; t < ROW_TAPS; ++t) {
            const uint b = t * BYTES_PER_PIXEL, k = b / 4, bits = (b % 4) * 8;
            // The pixel's bytes, low first; one that straddles two stream words takes the second's low bytes.
            const uint v = (bits == 0 || bits + 8 * BYTES_PER_PIXEL <= 32 || k + 1 >= SPAN_WORDS)
                               ? stream[k] >> bits
                               : ((stream[k] >> bits) | (stream[k + 1] << (32u - bits)));
            const int col = fx0 + int(t);
            const float w = col <= fx1 ? max(0.0, 1.0 - abs(float(col) - cx) * invX) : 0.0;
            sum += w * (BYTES_PER_PIXEL == 1 ? vec3(float(v & 0xffu)) : colourOf(v));
            total += w;
        }
    } else if (TEXEL_FRAME && BYTES_PER_PIXEL > 1) {
        // lo and hi are words wi and wi + 1, which hold the pixel at byte `a`; a pixel of at most 4 bytes
        // moves the pair by at most one word. The fetch past the last word is clamped (and never used).
        uint a = p.frameWordsOffset + (p.cropY + r) * p.frameRowBytes + uint(fx0) * BYTES_PER_PIXEL;
        const int last = textureSize(frameWords) - 1;
        uint wi = a >> 2;
        uint lo = texelFetch(frameWords, int(wi)).x;
        uint hi = texelFetch(frameWords, min(int(wi) + 1, last)).x;
        if (ROW_TAPS > 0) {
            [[unroll]] for (uint t = 0; t < ROW_TAPS; ++t) {
                ROW_TAP_WORDS(fx0 + int(t))
            }
        } else {
            for (int x = fx0; x <= fx1; ++x) {
                ROW_TAP_WORDS(x)
            }
        }
    } else {
        if (ROW_TAPS > 0) {
            [[unroll]] for (uint t = 0; t < ROW_TAPS; ++t) {
                ROW_TAP_PIXEL(fx0 + int(t))
            }
        } else {
            for (int x = fx0; x <= fx1; ++x) {
                ROW_TAP_PIXEL(x)
            }
        }
    }
    rows[i] = vec4(sum / max(total, 1e-20), 0.0);
}

void main() {
    if (PASS == 1) {
        filterRow();
        return;
    }
    const uint i = linearGroup() * VKFACE_WG_PREPROCESS + gl_LocalInvocationID.x;
    if (i >= OUT_W * OUT_H) {
        return;
    }
    const uint ox = i % OUT_W;
    const uint oy = i / OUT_W;
    const float scaleX = float(p.cropWidth) / float(OUT_W);
    const float scaleY = float(p.cropHeight) / float(OUT_H);
    const uint x0 = p.cropX;
    const uint y0 = p.cropY;
    const uint x1 = p.cropX + p.cropWidth - 1u;
    const uint y1 = p.cropY + p.cropHeight - 1u;

    vec3 rgb = vec3(0.0);
    if (!ANTIALIAS || (scaleX <= 1.0 && scaleY <= 1.0)) {
        // Bilinear: with the sample position clamped into the crop, as a resize of the cropped image does.
        // The position (o + 0.5) * crop / out - 0.5 is split into whole and fractional parts in integers: a
        // float coordinate near 640 would carry only 1/16000 of a pixel of precision.
        uint ix = 0, iy = 0;
        float fx = 0.0, fy = 0.0;
        const int nx = int((2u * ox + 1u) * p.cropWidth) - int(OUT_W);
        const int ny = int((2u * oy + 1u) * p.cropHeight) - int(OUT_H);
        if (nx > 0) {
            ix = uint(nx) / (2u * OUT_W);
            fx = float(uint(nx) % (2u * OUT_W)) / float(2u * OUT_W);
        }
        if (ny > 0) {
            iy = uint(ny) / (2u * OUT_H);
            fy = float(uint(ny) % (2u * OUT_H)) / float(2u * OUT_H);
        }
        if (ix >= p.cropWidth - 1u) {
            ix = p.cropWidth - 1u;
            fx = 0.0;
        }
        if (iy >= p.cropHeight - 1u) {
            iy = p.cropHeight - 1u;
            fy = 0.0;
        }
        ix += x0;
        iy += y0;
        const uint ix1 = min(ix + 1u, x1);
        const uint iy1 = min(iy + 1u, y1);
        const vec3 top = mix(pixel(ix, iy), pixel(ix1, iy), fx);
        const vec3 bottom = mix(pixel(ix, iy1), pixel(ix1, iy1), fx);
        rgb = mix(top, bottom, fy);
    } else if (PASS == 2) {
        // The rows PASS 1 filtered across, filtered down.
        int fy0, fy1;
        float cy, supportY;
        sampleAxis(float(oy), scaleY, float(p.cropY), y0, y1, fy0, fy1, cy, supportY);
        const float invY = 1.0 / supportY;
        float totalY = 0.0;
        if (COLUMN_TAPS > 0) {
            // (At least one texel: an array of none is not valid SPIR-V in the pipelines that take the loop.)
            vec4 taps[COLUMN_TAPS > 0 ? COLUMN_TAPS : 1];
            [[unroll]] for (uint t = 0; t < COLUMN_TAPS; ++t) {
                const uint y = uint(min(fy0 + int(t), fy1));
                taps[t] = texelFetch(rowTexels, int((y - y0) * OUT_W + ox));
            }
            [[unroll]] for (uint t = 0; t < COLUMN_TAPS; ++t) {
                const int y = fy0 + int(t);
                const float wy = y <= fy1 ? max(0.0, 1.0 - abs(float(y) - cy) * invY) : 0.0;
                rgb += wy * taps[t].rgb;
                totalY += wy;
            }
        } else {
            for (int y = fy0; y <= fy1; ++y) {
                const float wy = max(0.0, 1.0 - abs(float(y) - cy) * invY);
                rgb += wy * texelFetch(rowTexels, int((uint(y) - y0) * OUT_W + ox)).rgb;
                totalY += wy;
            }
        }
        rgb /= max(totalY, 1e-20);
    } else {
        int fx0, fx1, fy0, fy1;
        float cx, cy, supportX, supportY;
        sampleAxis(float(ox), scaleX, float(p.cropX), x0, x1, fx0, fx1, cx, supportX);
        sampleAxis(float(oy), scaleY, float(p.cropY), y0, y1, fy0, fy1, cy, supportY);
        // The filter is separable: each row's taps are summed with the column weights, then weighted by the
        // row's; the column weights sum to the same total in every row.
        const float invX = 1.0 / supportX, invY = 1.0 / supportY;
        float totalX = 0.0, totalY = 0.0;
        for (int x = fx0; x <= fx1; ++x) {
            totalX += max(0.0, 1.0 - abs(float(x) - cx) * invX);
        }
        for (int y = fy0; y <= fy1; ++y) {
            const float wy = max(0.0, 1.0 - abs(float(y) - cy) * invY);
            vec3 row = vec3(0.0);
            for (int x = fx0; x <= fx1; ++x) {
                row += max(0.0, 1.0 - abs(float(x) - cx) * invX) * pixel(uint(x), uint(y));
            }
            rgb += wy * row;
            totalY += wy;
        }
        rgb /= max(totalX * totalY, 1e-20);
    }

    const uint plane = OUT_W * OUT_H;
    if (OUT_C == 1) {
        const float v = BYTES_PER_PIXEL == 1 ? rgb.r : dot(rgb, vec3(0.299, 0.587, 0.114));
        dst[p.outOffset + i] = (v / 255.0 - p.mean0) * p.invStd0;
    } else {
        dst[p.outOffset + i] = (rgb.r / 255.0 - p.mean0) * p.invStd0;
        dst[p.outOffset + plane + i] = (rgb.g / 255.0 - p.mean1) * p.invStd1;
        dst[p.outOffset + 2 * plane + i] = (rgb.b / 255.0 - p.mean2) * p.invStd2;
    }
}
