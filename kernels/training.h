// Shared by GLSL and C++: workgroup sizes and push-constant blocks of the training kernels (backward passes,
// losses, the optimizer), so each exists in one place. Members are 4-byte scalars only, so std430 push
// constants and C++ agree on every offset. Tensors are NCHW float32 views as in config.h: element `offset`
// is item 0's first, item n starts `batchStride` elements later.
#ifndef VKFACE_KERNELS_TRAINING_H
#define VKFACE_KERNELS_TRAINING_H

#include "config.h"

#ifdef __cplusplus
#include <cstdint>
namespace vkface::kernels {
using uint = std::uint32_t;
#endif

// Data augmentation (augment.comp, engine/ops/augment.hpp). One item's record, written by the host per batch:
// output pixel coordinates (pixel centres at +0.5) map to stored-frame coordinates by the matrix m; the filter
// is a triangle of half-width 1 / invSupport along each output axis (the rect's axes, turned by cosR, sinR),
// its taps within a box of half-extent extent about the sample centre, kept inside the clip rect (inclusive
// pixel indices) where the centre is clamped too.
struct AugmentItem {
    uint frame; // the frame's index in the frame buffer
    uint seed;  // augmentNoise's key (already hashed from the item's seed)
    float m00;
    float m01;
    float m02;
    float m10;
    float m11;
    float m12;
    float cosR;
    float sinR;
    float invSupportX;
    float invSupportY;
    float extentX;
    float extentY;
    float clipX0;
    float clipY0;
    float clipX1;
    float clipY1;
    float brightness;
    float contrast;
    float noise;
};

struct AugmentPush {
    uint batch; // items per output
    uint outOffset0;
    uint outBatchStride0;
    uint outOffset1; // the second output (items batch .. 2 batch - 1), where there is one
    uint outBatchStride1;
};

#define VKFACE_AUGMENT_CONSTANTS(X)                                                                                    \
    X(0, uint, OUT_W, 1)                                                                                               \
    X(1, uint, OUT_H, 1)                                                                                               \
    X(2, uint, CHANNELS, 3) /* 3: RGB frames and outputs; 1: gray */                                                   \
    X(3, uint, FRAME_W, 96)                                                                                            \
    X(4, uint, FRAME_H, 72)                                                                                            \
    X(5, bool, TEXEL_FRAMES, false) /* the frames through binding 4's texel view, not binding 0 */
VKFACE_KERNEL_CONSTANTS(AugmentConstants, VKFACE_AUGMENT_CONSTANTS)

// The augmentation's noise, one definition for the kernel and C++ (the CPU reference computes the same): a
// 32-bit integer mix (xor-shift and odd multiplies, a bijection), and a unit-variance variate from four hashed
// counters (the sum of four uniforms, centred: an Irwin-Hall approximation of a Gaussian, within +-2 sqrt 3).
#ifdef __cplusplus
#define VKFACE_SHARED inline
#else
#define VKFACE_SHARED
#endif
VKFACE_SHARED uint augmentHash(uint x) {
    x ^= x >> 16;
    x *= 0x21f0aaadu;
    x ^= x >> 15;
    x *= 0x735a2d97u;
    x ^= x >> 15;
    return x;
}
// Element `element` (c * OUT_H * OUT_W + y * OUT_W + x) of the item whose key is `key` (augmentHash(seed)).
VKFACE_SHARED float augmentNoise(uint key, uint element) {
    float sum = 0.0f;
    for (uint k = 0u; k < 4u; ++k) {
        sum += float(augmentHash(key + element * 4u + k) >> 8u) * (1.0f / 16777216.0f);
    }
    return (sum - 2.0f) * 1.7320508f;
}
#undef VKFACE_SHARED

// The matrix product's tile: a workgroup of GEMM_LANES_X x GEMM_LANES_Y invocations, each computing
// GEMM_BLOCK x GEMM_BLOCK outputs (register blocking: 2 * GEMM_BLOCK shared loads feed GEMM_BLOCK^2 FMAs),
// over steps of GEMM_TILE_K along the reduction held in shared memory.
#define VKFACE_GEMM_LANES_X 8
#define VKFACE_GEMM_LANES_Y 8
#define VKFACE_GEMM_BLOCK 8
#define VKFACE_GEMM_TILE_M (VKFACE_GEMM_LANES_Y * VKFACE_GEMM_BLOCK)
#define VKFACE_GEMM_TILE_N (VKFACE_GEMM_LANES_X * VKFACE_GEMM_BLOCK)
#define VKFACE_GEMM_TILE_K 16

// How the product's operands are addressed (specialization constants A_MODE, B_MODE, C_MODE of gemm.comp).
// Dense: element (r, c) at offset + r * rowStride + c * colStride.
#define VKFACE_GEMM_DENSE 0
// A(channel, p) or C(channel, p) of an NCHW tensor, p = n * plane + pixel: rowStride is the batch stride.
#define VKFACE_GEMM_CHANNELS 1
// A(ci, k) = W[co][ci][kh][kw] of OIHW weights, k = co * KH * KW + kh * KW + kw (the input gradient's A).
#define VKFACE_GEMM_WEIGHTS_T 2
// B(q, p) = X[n][ci][oy * SH + kh - PT][ox * SW + kw - PL] (0 outside), q = (ci, kh, kw), p = (n, oy, ox):
// the convolution's input unrolled into patches; rowStride is X's batch stride.
#define VKFACE_GEMM_PATCHES 3
// B(p, q): the same, transposed (the weight gradient's B).
#define VKFACE_GEMM_PATCHES_T 4
// B(k, p) = dY[n][co][oy][ox] where (y, x) = (oy * SH + kh - PT, ox * SW + kw - PL), k = (co, kh, kw),
// p = (n, y, x) over the input grid, 0 where no output reads (y, x) through (kh, kw): the input gradient's B.
#define VKFACE_GEMM_GRAD_PATCHES 5

// Bias added to each output (BIAS_MODE).
#define VKFACE_GEMM_BIAS_NONE 0
#define VKFACE_GEMM_BIAS_PER_COLUMN 1 // bias[n]: a fully connected layer's outputs are columns
#define VKFACE_GEMM_BIAS_PER_ROW 2    // bias[m]: a convolution's output channels are rows

struct GemmParams {
    uint m;
    uint n;
    uint k;
    uint aOffset;
    uint aRowStride;
    uint aColStride;
    uint bOffset;
    uint bRowStride;
    uint bColStride;
    uint cOffset;
    uint cRowStride;
    uint biasOffset;
};

#define VKFACE_WG_TRAIN 64

// Sum of a gradient over the batch and the pixels of each channel (a bias's gradient).
struct BiasGradParams {
    uint batch;
    uint inOffset;
    uint inBatchStride;
    uint outOffset;
};

struct ActivationBackwardParams {
    uint batch;
    uint yOffset; // the forward's output
    uint yBatchStride;
    uint dyOffset;
    uint dyBatchStride;
    uint dxOffset;
    uint dxBatchStride;
};

struct MaxPoolBackwardParams {
    uint batch;
    uint xOffset; // the forward's input
    uint xBatchStride;
    uint dyOffset;
    uint dyBatchStride;
    uint dxOffset;
    uint dxBatchStride;
};

#define VKFACE_LOSS_L2 0       // mean over all elements of (p - t)^2
#define VKFACE_LOSS_LOGISTIC 1 // mean over all elements of the binary cross-entropy of sigmoid(p) against t

struct LossParams {
    uint batch;
    uint pOffset;
    uint pBatchStride;
    uint tOffset;
    uint tBatchStride;
    uint gOffset;
    uint gBatchStride;
    uint lossOffset;
};

struct AdagradParams {
    uint count;
    uint wOffset; // in the storage bindings
    uint gOffset;
    uint hOffset;
    float learningRate;
    float epsilon;
    uint wTexel; // in the texel bindings (TEXEL_INPUT)
    uint gTexel;
    uint hTexel;
};
#define VKFACE_ADAGRAD_CONSTANTS(X) X(0, bool, TEXEL_INPUT, false)
VKFACE_KERNEL_CONSTANTS(AdagradConstants, VKFACE_ADAGRAD_CONSTANTS)

// Specialization constants, as config.h declares every kernel's: X(constant_id, type, name, default).
#define VKFACE_GEMM_CONSTANTS(X)                                                                                       \
    X(0, uint, A_MODE, VKFACE_GEMM_DENSE)                                                                              \
    X(1, uint, B_MODE, VKFACE_GEMM_DENSE)                                                                              \
    X(2, uint, C_MODE, VKFACE_GEMM_DENSE)                                                                              \
    X(3, uint, BIAS_MODE, VKFACE_GEMM_BIAS_NONE)                                                                       \
    X(4, bool, RELU, false)                                                                                            \
    X(5, bool, ACCUMULATE, false)                                                                                      \
    X(6, uint, CIN, 1) /* the convolution's geometry, for the gathered modes */                                        \
    X(7, uint, H_IN, 1)                                                                                                \
    X(8, uint, W_IN, 1)                                                                                                \
    X(9, uint, H_OUT, 1)                                                                                               \
    X(10, uint, W_OUT, 1)                                                                                              \
    X(11, uint, K_H, 1)                                                                                                \
    X(12, uint, K_W, 1)                                                                                                \
    X(13, uint, STRIDE_H, 1)                                                                                           \
    X(14, uint, STRIDE_W, 1)                                                                                           \
    X(15, int, PAD_TOP, 0)                                                                                             \
    X(16, int, PAD_LEFT, 0)                                                                                            \
    X(17, uint, A_PLANE, 1)                                                                                            \
    X(18, uint, C_PLANE, 1)                                                                                            \
    X(19, uint, BLOCK_M, VKFACE_GEMM_BLOCK) /* 4 or VKFACE_GEMM_BLOCK rows per invocation */
VKFACE_KERNEL_CONSTANTS(GemmConstants, VKFACE_GEMM_CONSTANTS)

#define VKFACE_LOSS_CONSTANTS(X)                                                                                       \
    X(0, uint, FEATURES, 1)                                                                                            \
    X(1, uint, KIND, VKFACE_LOSS_L2)
VKFACE_KERNEL_CONSTANTS(LossConstants, VKFACE_LOSS_CONSTANTS)

#define VKFACE_ACTIVATION_BACKWARD_CONSTANTS(X)                                                                        \
    X(0, uint, COUNT, 1)                                                                                               \
    X(1, uint, KIND, 0) /* 0 ReLU, 1 sigmoid (as activation.comp) */
VKFACE_KERNEL_CONSTANTS(ActivationBackwardConstants, VKFACE_ACTIVATION_BACKWARD_CONSTANTS)

// maxpool2d_backward reads the forward pass's geometry: VKFACE_MAXPOOL2D_CONSTANTS (config.h).
// and these (ids after the geometry's). TILED: windows that tile the input (kernel = stride, no padding or
// dilation), one invocation per window writing its inputs' gradients, instead of one per input recomputing
// the argmax of every window it lies in. RELU_INPUT: x is a ReLU's output and dx the gradient of that ReLU's
// input (ActivationBackward's ReLU fused: zero where x <= 0).
#define VKFACE_MAXPOOL2D_BACKWARD_CONSTANTS(X)                                                                         \
    X(13, bool, TILED, false)                                                                                          \
    X(14, bool, RELU_INPUT, false)                                                                                     \
    X(15, bool, TEXEL_INPUT, false)
VKFACE_KERNEL_CONSTANTS(MaxPool2dBackwardConstants, VKFACE_MAXPOOL2D_BACKWARD_CONSTANTS)

// A convolution's weight set packed on the device for conv2d.comp (conv2d_pack.comp): offsets of the source
// weights and bias, and of the set's packed weights and bias, in floats from their bindings' starts.
struct Conv2dPackParams {
    uint weightsIn;
    uint biasIn;
    uint weightsOut;
    uint biasOut;
};
#define VKFACE_CONV2D_PACK_OIHW 0    // conv2d.comp's layout, from OIHW weights
#define VKFACE_CONV2D_PACK_FLIPPED 1 // the same, from the weights of the convolution whose input gradient it is
#define VKFACE_CONV2D_PACK_PLAIN 2   // OIHW copied as it is
#define VKFACE_CONV2D_PACK_CONSTANTS(X)                                                                                \
    X(0, uint, C_IN, 1)                                                                                                \
    X(1, uint, C_OUT, 1)                                                                                               \
    X(2, uint, K_H, 1)                                                                                                 \
    X(3, uint, K_W, 1)                                                                                                 \
    X(4, uint, OC_VEC4, 1)                                                                                             \
    X(5, uint, PADDED_OUT, 4) /* output channels rounded up to whole channel groups; 0 for PLAIN */                    \
    X(6, uint, LAYOUT, VKFACE_CONV2D_PACK_OIHW)                                                                        \
    X(7, bool, HAS_BIAS, false)
VKFACE_KERNEL_CONSTANTS(Conv2dPackConstants, VKFACE_CONV2D_PACK_CONSTANTS)

// A convolution's weight and bias gradients (conv2d_weight_grad.comp): offsets in floats from the bindings'
// starts (x and dy: of item 0, in their texel views when TEXEL_INPUT); items [0, batch) of the dispatch, split
// into SPLITS runs of itemsPerSplit; with accumulate, PHASE 0 adds to the partial sums instead of writing them
// (a batch recorded as several dispatches, on devices whose texel views hold fewer items).
struct Conv2dWeightGradParams {
    uint batch;
    uint itemsPerSplit;
    uint accumulate;
    uint xOffset;
    uint xBatchStride;
    uint dyOffset;
    uint dyBatchStride;
    uint partialOffset;
    uint dwOffset;
    uint dbOffset;
};
// CO_VEC4 * 4 output channels, KH_BLOCK kernel rows and OX_BLOCK output columns a step per invocation
// (engine/ops/conv2d_weight_grad.hpp, Conv2dWeightGradTiling); WG_SIZE the workgroup (local_size_x_id 17).
#define VKFACE_CONV2D_WEIGHT_GRAD_CONSTANTS(X)                                                                         \
    X(0, uint, C_IN, 1)                                                                                                \
    X(1, uint, H_IN, 1)                                                                                                \
    X(2, uint, W_IN, 1)                                                                                                \
    X(3, uint, C_OUT, 1)                                                                                               \
    X(4, uint, H_OUT, 1)                                                                                               \
    X(5, uint, W_OUT, 1)                                                                                               \
    X(6, uint, K_H, 1)                                                                                                 \
    X(7, uint, K_W, 1)                                                                                                 \
    X(8, uint, STRIDE_H, 1)                                                                                            \
    X(9, uint, STRIDE_W, 1)                                                                                            \
    X(10, int, PAD_TOP, 0)                                                                                             \
    X(11, int, PAD_LEFT, 0)                                                                                            \
    X(12, uint, CO_VEC4, 1)                                                                                            \
    X(13, uint, KH_BLOCK, 1)                                                                                           \
    X(14, uint, OX_BLOCK, 4)                                                                                           \
    X(15, uint, SPLITS, 1)                                                                                             \
    X(16, uint, PHASE, 0) /* 0: partial sums; 1: their sum */                                                          \
    X(17, uint, WG_SIZE, 32)                                                                                           \
    X(18, bool, TEXEL_INPUT, false)
VKFACE_KERNEL_CONSTANTS(Conv2dWeightGradConstants, VKFACE_CONV2D_WEIGHT_GRAD_CONSTANTS)

// The fully connected layer's gradient products (fully_connected_backward.comp): rows x cols of C from a
// reduction over k; offsets and strides in floats (whole vec4s) from the bindings' starts. A(r, k) is at
// aOffset + r * aStride + k (A_KCONTIG) or aOffset + k * aStride + r; B[k][c] at bOffset + k * bStride + c;
// C[r][c] at cOffset + r * cStride + c, added to with accumulate.
struct FcBackwardParams {
    uint rows;
    uint cols;
    uint k;
    uint accumulate;
    uint aOffset;
    uint aStride;
    uint bOffset;
    uint bStride;
    uint cOffset;
    uint cStride;
};
#define VKFACE_FC_BACKWARD_ROWS 8  // R_BLOCK
#define VKFACE_FC_BACKWARD_VEC4S 4 // C_VEC4: 16 columns
#define VKFACE_FC_BACKWARD_WG 32
#define VKFACE_FC_BACKWARD_CONSTANTS(X)                                                                                \
    X(0, bool, A_KCONTIG, false)                                                                                       \
    X(1, uint, R_BLOCK, VKFACE_FC_BACKWARD_ROWS)                                                                       \
    X(2, uint, C_VEC4, VKFACE_FC_BACKWARD_VEC4S)                                                                       \
    X(3, uint, WG_SIZE, VKFACE_FC_BACKWARD_WG)
VKFACE_KERNEL_CONSTANTS(FcBackwardConstants, VKFACE_FC_BACKWARD_CONSTANTS)

// The fully connected layer's forward over a training batch (fully_connected_batched.comp): y[n][o] =
// act(sum_i x[n][i] W[o][i] + b[o]) for `batch` items and `outputs` outputs over `k` inputs, i cut into `slices`
// slices of sliceVec4s vec4s. Offsets and strides in floats from the bindings' starts (x and W in whole vec4s; W's
// rows are k apart); partial sums at partial[(slice * batch + n) * outputs + o].
struct FcBatchedParams {
    uint batch;
    uint outputs;
    uint k;
    uint slices;
    uint sliceVec4s;
    uint xOffset;
    uint xStride;
    uint wOffset;
    uint bOffset;
    uint yOffset;
    uint yStride;
};
#define VKFACE_FC_BATCHED_ITEMS 8 // ITEMS: items per invocation
#define VKFACE_FC_BATCHED_OUTS 8  // OUTS: outputs per invocation
#define VKFACE_FC_BATCHED_WG 32
#define VKFACE_FC_BATCHED_CONSTANTS(X)                                                                                 \
    X(0, bool, REDUCE, false)                                                                                          \
    X(1, bool, RELU, false)                                                                                            \
    X(2, uint, ITEMS, VKFACE_FC_BATCHED_ITEMS)                                                                         \
    X(3, uint, OUTS, VKFACE_FC_BATCHED_OUTS)                                                                           \
    X(4, uint, WG_SIZE, VKFACE_FC_BATCHED_WG)
VKFACE_KERNEL_CONSTANTS(FcBatchedConstants, VKFACE_FC_BATCHED_CONSTANTS)

#define VKFACE_BIAS_GRAD_CONSTANTS(X)                                                                                  \
    X(0, uint, CHANNELS, 1)                                                                                            \
    X(1, uint, PLANE, 1)
VKFACE_KERNEL_CONSTANTS(BiasGradConstants, VKFACE_BIAS_GRAD_CONSTANTS)

#ifdef __cplusplus
} // namespace vkface::kernels
#endif

#endif
