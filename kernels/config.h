// Shared by GLSL and C++: workgroup sizes and the push-constant block of every kernel, so each exists in one
// place. Members are 4-byte scalars and arrays of them only, so std430 (GLSL push constants) and C++ agree on
// every offset.
//
// Tensors are NCHW float32 unless a kernel says otherwise. Every tensor a kernel reads or writes is a view:
// element `offset` of its buffer is element 0 of batch item 0, and batch item n starts `batchStride` elements
// later. Producers of a concatenation write straight into their slice of the consumer's input this way.
#ifndef VKFACE_KERNELS_CONFIG_H
#define VKFACE_KERNELS_CONFIG_H

#ifdef __cplusplus
#include <cstdint>
namespace vkface::kernels {
using uint = std::uint32_t;
#define VKFACE_KERNEL_STRUCT(name) struct name
#else
#define VKFACE_KERNEL_STRUCT(name) struct name
#endif

// Workgroup sizes (1-D). Lavapipe runs a workgroup as a loop over 8-wide SIMD subgroups on one thread;
// GPUs want at least a full wave. 64 serves both.
#define VKFACE_WG_CONV2D 64
#define VKFACE_WG_MAXPOOL2D 64
#define VKFACE_WG_FC 64
#define VKFACE_WG_ELEMENTWISE 64
#define VKFACE_WG_PREPROCESS 64

// A grid larger than maxComputeWorkGroupCount.x (65535 is the guaranteed minimum) is folded into y;
// a kernel computes its linear workgroup index as y * gl_NumWorkGroups.x + x and returns past the end.
#define VKFACE_MAX_GROUPS_X 65535

VKFACE_KERNEL_STRUCT(TensorViewParams) {
    uint offset;
    uint batchStride;
};

// Convolutions of the same shapes on different inputs (the towers of frame t and frame t-k) share one
// dispatch: instance i reads its input at inOffset[i], writes at outOffset[i] and uses weight set weightSet[i].
#define VKFACE_CONV2D_MAX_INSTANCES 4

VKFACE_KERNEL_STRUCT(Conv2dParams) {
    uint batch;
    uint inBatchStride;
    uint outBatchStride;
    uint instances;
    uint inOffset[VKFACE_CONV2D_MAX_INSTANCES];
    uint outOffset[VKFACE_CONV2D_MAX_INSTANCES];
    uint weightSet[VKFACE_CONV2D_MAX_INSTANCES];
};

VKFACE_KERNEL_STRUCT(MaxPool2dParams) {
    uint batch;
    uint inOffset;
    uint inBatchStride;
    uint outOffset;
    uint outBatchStride;
};

// Weight storage of the fully connected kernel (engine/tensor.hpp, Precision): weights packed in 32-bit words.
#define VKFACE_WEIGHTS_FP32 0 // one float per word
#define VKFACE_WEIGHTS_FP16 1 // two halves per word, low half first
// four bytes per word, low byte first, each q + 128 for a signed q in [-127, 127], times a scale per output
#define VKFACE_WEIGHTS_INT8 2

VKFACE_KERNEL_STRUCT(FullyConnectedParams) {
    uint batch;
    uint inOffset;
    uint inBatchStride;
    uint outOffset;
    uint outBatchStride;
    uint featureBegin; // the first output feature this weight chunk computes
};

VKFACE_KERNEL_STRUCT(ActivationParams) {
    uint batch;
    uint inOffset;
    uint inBatchStride;
    uint outOffset;
    uint outBatchStride;
};

VKFACE_KERNEL_STRUCT(GateParams) {
    uint batch;
    uint logitOffset;
    uint logitBatchStride;
    uint inOffset;
    uint inBatchStride;
    uint outOffset;
    uint outBatchStride;
};

VKFACE_KERNEL_STRUCT(ElementwiseParams) {
    uint batch;
    uint aOffset;
    uint aBatchStride;
    uint bOffset;
    uint bBatchStride;
    uint outOffset;
    uint outBatchStride;
};

// How the second operand of an elementwise op is indexed.
#define VKFACE_BROADCAST_SAME 0      // b has a's shape
#define VKFACE_BROADCAST_SCALAR 1    // one value for everything
#define VKFACE_BROADCAST_PER_ITEM 2  // one item's worth, shared by every batch item
#define VKFACE_BROADCAST_PER_BATCH 3 // one value per batch item

VKFACE_KERNEL_STRUCT(ConcatParams) {
    uint batch;
    uint count; // elements per batch item copied
    uint inOffset;
    uint inBatchStride;
    uint outOffset;
    uint outBatchStride;
};

// The gate's alpha and beta live in a buffer, not in push constants, so that a recorded network picks up
// new values on its next run.
VKFACE_KERNEL_STRUCT(GateControls) {
    float alpha;
    float beta;
};

// Roofline microkernels (engine/roofline.hpp).
#define VKFACE_WG_ROOFLINE 64
VKFACE_KERNEL_STRUCT(RooflineParams) {
    float a; // the FMA kernel computes acc = acc * a + b, with a and b unknown to the compiler
    float b;
    uint loadsPerInvocation; // the read kernel's vec4 loads per invocation, strided by the grid
    uint invocations;
};

// Input frame formats of the preprocess kernel.
#define VKFACE_PIXELS_GRAY8 0
#define VKFACE_PIXELS_RGB8 1
#define VKFACE_PIXELS_BGR8 2
#define VKFACE_PIXELS_RGBA8 3
#define VKFACE_PIXELS_BGRA8 4

VKFACE_KERNEL_STRUCT(PreprocessParams) {
    uint frameByteOffset;
    uint frameWidth;
    uint frameHeight;
    uint frameRowBytes;
    uint cropX; // the crop rectangle, in whole frame pixels
    uint cropY;
    uint cropWidth;
    uint cropHeight;
    float mean0;
    float mean1;
    float mean2;
    float invStd0;
    float invStd1;
    float invStd2;
    uint outOffset;
    uint frameWordsOffset; // the frame's first byte in its R32_UINT view (binding 5), or RGBA32UI (6) for QUAD_FRAME
};

#undef VKFACE_KERNEL_STRUCT
#ifdef __cplusplus
} // namespace vkface::kernels
#endif

#endif
