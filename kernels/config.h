// Shared by GLSL and C++: workgroup sizes, the push-constant block and the specialization constants of every
// kernel, so each exists in one place. Push-constant members are 4-byte scalars and arrays of them only, so
// std430 (GLSL push constants) and C++ agree on every offset.
//
// A kernel's specialization constants are one list, VKFACE_<KERNEL>_CONSTANTS(X), of X(constant_id, type, name,
// default): the shader declares them with VKFACE_SPEC_DECLARE, C++ gets a struct of the same names (filled with
// designated initializers) whose values() the pipeline passes by id; ComputePipeline checks them against the
// SPIR-V's own SpecIds and types, so a constant the two sides disagree on fails with the kernel's name.
//
// Tensors are NCHW float32 unless a kernel says otherwise. Every tensor a kernel reads or writes is a view:
// element `offset` of its buffer is element 0 of batch item 0, and batch item n starts `batchStride` elements
// later. Producers of a concatenation write straight into their slice of the consumer's input this way.
#ifndef VKFACE_KERNELS_CONFIG_H
#define VKFACE_KERNELS_CONFIG_H

#ifdef __cplusplus
#include <bit>
#include <cstdint>
#include <vector>
namespace vkface::kernels {
using uint = std::uint32_t;
#define VKFACE_KERNEL_STRUCT(name) struct name

enum class SpecType : std::uint32_t { Bool, Uint, Int, Float };
// One specialization constant as the pipeline passes it: 4 bytes (bools as VkBool32).
struct SpecValue {
    std::uint32_t id = 0;
    SpecType type = SpecType::Uint;
    std::uint32_t bits = 0;
    const char* name = "";
    static SpecValue of(std::uint32_t id, const char* name, bool v) { return {id, SpecType::Bool, v ? 1u : 0u, name}; }
    static SpecValue of(std::uint32_t id, const char* name, std::uint32_t v) { return {id, SpecType::Uint, v, name}; }
    static SpecValue of(std::uint32_t id, const char* name, std::int32_t v) {
        return {id, SpecType::Int, static_cast<std::uint32_t>(v), name};
    }
    static SpecValue of(std::uint32_t id, const char* name, float v) {
        return {id, SpecType::Float, std::bit_cast<std::uint32_t>(v), name};
    }
};
#define VKFACE_SPEC_FIELD(id, type, name, value) type name = value;
#define VKFACE_SPEC_VALUE(id, type, name, value) SpecValue::of(id, #name, name),
#define VKFACE_KERNEL_CONSTANTS(Struct, LIST)                                                                          \
    struct Struct {                                                                                                    \
        LIST(VKFACE_SPEC_FIELD)                                                                                        \
        std::vector<SpecValue> values() const { return {LIST(VKFACE_SPEC_VALUE)}; }                                    \
    };
#else
#define VKFACE_KERNEL_STRUCT(name) struct name
#define VKFACE_SPEC_DECLARE(id, type, name, value) layout(constant_id = id) const type name = value;
#define VKFACE_KERNEL_CONSTANTS(Struct, LIST)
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

// Specialization constants, kernel by kernel (see the top of this file).
#define VKFACE_ACTIVATION_CONSTANTS(X)                                                                                 \
    X(0, uint, ACT_COUNT, 1)                                                                                           \
    X(1, uint, ACT_KIND, 0) /* 0 ReLU, 1 sigmoid */
VKFACE_KERNEL_CONSTANTS(ActivationConstants, VKFACE_ACTIVATION_CONSTANTS)

#define VKFACE_ELEMENTWISE_CONSTANTS(X)                                                                                \
    X(0, uint, COUNT, 1)                                                                                               \
    X(1, uint, OP, 0) /* 0 add, 1 multiply */                                                                          \
    X(2, uint, B_MODE, VKFACE_BROADCAST_SAME)
VKFACE_KERNEL_CONSTANTS(ElementwiseConstants, VKFACE_ELEMENTWISE_CONSTANTS)

#define VKFACE_GATE_CONSTANTS(X) X(0, uint, COUNT, 1)
VKFACE_KERNEL_CONSTANTS(GateConstants, VKFACE_GATE_CONSTANTS)

#define VKFACE_MAXPOOL2D_CONSTANTS(X)                                                                                  \
    X(0, uint, CHANNELS, 1)                                                                                            \
    X(1, uint, H_IN, 1)                                                                                                \
    X(2, uint, W_IN, 1)                                                                                                \
    X(3, uint, H_OUT, 1)                                                                                               \
    X(4, uint, W_OUT, 1)                                                                                               \
    X(5, uint, K_H, 2)                                                                                                 \
    X(6, uint, K_W, 2)                                                                                                 \
    X(7, uint, STRIDE_H, 2)                                                                                            \
    X(8, uint, STRIDE_W, 2)                                                                                            \
    X(9, int, PAD_TOP, 0)                                                                                              \
    X(10, int, PAD_LEFT, 0)                                                                                            \
    X(11, uint, DIL_H, 1)                                                                                              \
    X(12, uint, DIL_W, 1)
VKFACE_KERNEL_CONSTANTS(MaxPool2dConstants, VKFACE_MAXPOOL2D_CONSTANTS)

// WG_SIZE is the workgroup (local_size_x_id 17). With TEXEL_INPUT and stride and dilation 1 across, ROW_VEC4
// reads binding 5 as an RGBA32F view, each input row segment four floats a fetch, shifted into place by its
// offset within a vec4. POOL_H x POOL_W: a fused max pool (1 x 1: none; OX_BLOCK is a multiple of
// POOL_W). UNROLL_ROWS: the kernel's rows straight-line inside the channel loop (the host chooses: conv2dTiling).
// WEIGHT_FORMAT: the weight storage (VKFACE_WEIGHTS_FP32 or _FP16), arithmetic fp32 either way; a texel fetch
// costs the same whatever it holds on a CPU driver, so fp16 halves the fetches.
#define VKFACE_CONV2D_CONSTANTS(X)                                                                                     \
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
    X(12, uint, DIL_H, 1)                                                                                              \
    X(13, uint, DIL_W, 1)                                                                                              \
    X(14, bool, RELU, false)                                                                                           \
    X(15, uint, OX_BLOCK, 4)                                                                                           \
    X(16, uint, OC_VEC4, 1)                                                                                            \
    X(17, uint, WG_SIZE, VKFACE_WG_CONV2D)                                                                             \
    X(18, bool, TEXEL_WEIGHTS, false)                                                                                  \
    X(19, bool, TEXEL_INPUT, false)                                                                                    \
    X(20, bool, ROW_VEC4, false)                                                                                       \
    X(21, uint, POOL_H, 1)                                                                                             \
    X(22, uint, POOL_W, 1)                                                                                             \
    X(23, bool, UNROLL_ROWS, false)                                                                                    \
    X(24, uint, WEIGHT_FORMAT, VKFACE_WEIGHTS_FP32)
VKFACE_KERNEL_CONSTANTS(Conv2dConstants, VKFACE_CONV2D_CONSTANTS)

// K_STEPS input features per invocation, WORDS uvec4s of weights per invocation per feature, PARTIALS partial
// sums per output as the host computed them, WG_SIZE the workgroup (local_size_x_id 13). UNROLL_STEPS: the loop
// over the K_STEPS features unrolled (the host's choice, fullyConnectedTiling). QUAD_ORDER, VEC4_INPUT and
// LANE_BLOCK: the weight and input layouts, described in fully_connected.comp.
#define VKFACE_FULLY_CONNECTED_CONSTANTS(X)                                                                            \
    X(0, uint, K, 1)        /* input features */                                                                       \
    X(1, uint, OUTPUTS, 1)  /* output features of this chunk */                                                        \
    X(2, uint, FEATURES, 1) /* output features of the whole layer */                                                   \
    X(3, bool, RELU, false)                                                                                            \
    X(4, uint, K_STEPS, 8)                                                                                             \
    X(5, uint, WORDS, 1)                                                                                               \
    X(6, uint, BATCH_TILE, 1)                                                                                          \
    X(7, uint, PHASE, 0) /* 0: the layer; 1: the second pass over partial sums */                                      \
    X(8, uint, WEIGHT_FORMAT, VKFACE_WEIGHTS_FP32)                                                                     \
    X(9, bool, SUBGROUP_REDUCE, false)                                                                                 \
    X(10, uint, PARTIALS, 1)                                                                                           \
    X(11, bool, TEXEL_WEIGHTS, false)                                                                                  \
    X(12, bool, TEXEL_INPUT, false)                                                                                    \
    X(13, uint, WG_SIZE, VKFACE_WG_FC)                                                                                 \
    X(14, bool, FUSED_SUM, false)                                                                                      \
    X(15, bool, UNROLL_STEPS, false)                                                                                   \
    X(16, bool, QUAD_ORDER, false)                                                                                     \
    X(17, bool, VEC4_INPUT, false)                                                                                     \
    X(18, uint, LANE_BLOCK, 1)
VKFACE_KERNEL_CONSTANTS(FullyConnectedConstants, VKFACE_FULLY_CONNECTED_CONSTANTS)

// PASS 0: the whole filter; 1: across each crop row; 2: down, from those rows. ROW_TAPS (PASS 1) and
// COLUMN_TAPS (PASS 2): the taps unrolled, at least as many as the crop needs (the host checks; taps past the
// last get weight 0); 0: a loop over the crop's taps (CPU drivers keep a loop's running sums in memory).
// QUAD_FRAME: PASS 1 with unrolled taps reads the frame through binding 6 (see preprocess.comp).
#define VKFACE_PREPROCESS_CONSTANTS(X)                                                                                 \
    X(0, uint, OUT_W, 1)                                                                                               \
    X(1, uint, OUT_H, 1)                                                                                               \
    X(2, uint, OUT_C, 3)                                                                                               \
    X(3, uint, FORMAT, VKFACE_PIXELS_RGB8)                                                                             \
    X(4, bool, ANTIALIAS, false)                                                                                       \
    X(5, bool, TEXEL_FRAME, false)                                                                                     \
    X(6, uint, PASS, 0)                                                                                                \
    X(7, uint, ROW_TAPS, 0)                                                                                            \
    X(8, bool, QUAD_FRAME, false)                                                                                      \
    X(9, uint, COLUMN_TAPS, 0)
VKFACE_KERNEL_CONSTANTS(PreprocessConstants, VKFACE_PREPROCESS_CONSTANTS)

#define VKFACE_ROOFLINE_FMA_CONSTANTS(X) X(0, uint, ITERATIONS, 1024)
VKFACE_KERNEL_CONSTANTS(RooflineFmaConstants, VKFACE_ROOFLINE_FMA_CONSTANTS)

#define VKFACE_ROOFLINE_READ_CONSTANTS(X)                                                                              \
    X(0, uint, LOADS, 8)                                                                                               \
    X(1, bool, TEXEL, false)                                                                                           \
    X(2, uint, LANE_BLOCK, 1)
VKFACE_KERNEL_CONSTANTS(RooflineReadConstants, VKFACE_ROOFLINE_READ_CONSTANTS)

#undef VKFACE_KERNEL_STRUCT
#ifdef __cplusplus
} // namespace vkface::kernels
#endif

#endif
