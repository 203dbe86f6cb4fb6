// Matrix product for training (kernels/gemm.comp): C = A B (+ C) (+ bias) (ReLU), M x N from a reduction over
// K, fp32. Operands are dense matrices with any row and column strides (so a transpose is a choice of strides)
// or are gathered from NCHW tensors by a convolution's geometry, which lets the fully connected layer's
// forward and both gradients and the convolution's weight and input gradients share one tiled kernel.
// Phases: create (the pipeline, specialised for the layouts and the geometry), record.
#pragma once

#include "engine/recorder.hpp"

#include <optional>

namespace vkface::ops {

// How an operand is addressed (kernels/training.h, VKFACE_GEMM_*).
enum class GemmLayout : std::uint32_t {
    Dense = 0,       // (r, c) at offset + r * rowStride + c * colStride
    Channels = 1,    // A or C: (channel, n * plane + pixel) of an NCHW tensor; rowStride is its batch stride
    WeightsT = 2,    // A: (ci, (co, kh, kw)) of OIHW weights
    Patches = 3,     // B: ((ci, kh, kw), (n, oy, ox)) of the convolution's input; rowStride its batch stride
    PatchesT = 4,    // B: the same, transposed
    GradPatches = 5, // B: ((co, kh, kw), (n, y, x)) of the output's gradient; rowStride its batch stride
};
enum class GemmBias : std::uint32_t { None = 0, PerColumn = 1, PerRow = 2 };

// A convolution's shapes as the gathered layouts see them (no dilation, one group).
struct ConvGeometry {
    std::uint32_t inChannels = 1, inHeight = 1, inWidth = 1;
    std::uint32_t outHeight = 1, outWidth = 1;
    std::uint32_t kernelH = 1, kernelW = 1;
    std::uint32_t strideH = 1, strideW = 1;
    std::uint32_t padTop = 0, padLeft = 0;
};

struct GemmConfig {
    GemmLayout a = GemmLayout::Dense, b = GemmLayout::Dense, c = GemmLayout::Dense;
    GemmBias bias = GemmBias::None;
    bool relu = false;
    bool accumulate = false;              // C += A B rather than C = A B
    ConvGeometry conv;                    // for the gathered layouts
    std::uint32_t aPlane = 1, cPlane = 1; // pixels per channel of A and C in the Channels layout
    // Rows of C per invocation, 4 or 8: a workgroup's tile is 8 times as many rows and 64
    // columns. Take 4 for products with few rows (a convolution's channels), 8 otherwise (twice the FMAs per
    // shared-memory load).
    std::uint32_t blockRows = 8;
};

// One operand: the view it lies in (bound by exactly the bytes it spans; addresses are relative to its
// offset) and its strides, as its layout reads them.
struct GemmOperand {
    TensorView span;
    std::uint32_t rowStride = 0;
    std::uint32_t colStride = 1;
};

struct GemmSize {
    std::uint32_t m = 1, n = 1, k = 1;
};

class Gemm {
public:
    static Result<Gemm> create(DeviceContext& device, const GemmConfig& config, std::string_view name);

    // bias: config().bias's values (the first at the view's offset), or nullopt when it is None. C must not
    // overlap A, B or the bias.
    void record(Recorder& recorder, GemmSize size, const GemmOperand& a, const GemmOperand& b,
                const std::optional<TensorView>& bias, const GemmOperand& c) const;

    const GemmConfig& config() const { return config_; }

private:
    GemmConfig config_;
    std::string name_;
    ComputePipeline pipeline_;
};

} // namespace vkface::ops

namespace vkface::ops {

// Rows of `rowFloats` floats that one storage-buffer binding can hold on this device (at most `maxBytes` when
// that is not 0): a weight matrix larger than a binding is split into chunks of whole rows.
std::uint32_t rowsPerBinding(const DeviceContext& device, std::uint64_t rowFloats, std::uint64_t maxBytes = 0);

} // namespace vkface::ops
