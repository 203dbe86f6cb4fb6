#include "engine/ops/gemm.hpp"

#include "kernels/training.h"

#include <fmt/format.h>

namespace vkface::ops {

namespace {
// The last element a dense operand reads, relative to its span, must lie inside the span.
void checkDense(const GemmOperand& op, std::uint32_t rows, std::uint32_t cols) {
    const std::uint64_t last = std::uint64_t(rows - 1) * op.rowStride + std::uint64_t(cols - 1) * op.colStride;
    const std::uint64_t spanned = std::uint64_t(op.span.shape.n - 1) * op.span.batchStride + op.span.shape.perItem();
    VKFACE_CHECK(last < spanned);
}
} // namespace

Result<Gemm> Gemm::create(DeviceContext& device, const GemmConfig& config, std::string_view name) {
    const bool aOk =
        config.a == GemmLayout::Dense || config.a == GemmLayout::Channels || config.a == GemmLayout::WeightsT;
    const bool bOk = config.b == GemmLayout::Dense || config.b == GemmLayout::Patches ||
                     config.b == GemmLayout::PatchesT || config.b == GemmLayout::GradPatches;
    const bool cOk = config.c == GemmLayout::Dense || config.c == GemmLayout::Channels;
    if (!aOk || !bOk || !cOk) {
        return makeError(fmt::format("{}: that layout is not available for that operand of the matrix product", name));
    }
    const ConvGeometry& g = config.conv;
    if (g.inChannels == 0 || g.inHeight == 0 || g.inWidth == 0 || g.outHeight == 0 || g.outWidth == 0 ||
        g.kernelH == 0 || g.kernelW == 0 || g.strideH == 0 || g.strideW == 0 || config.aPlane == 0 ||
        config.cPlane == 0) {
        return makeError(fmt::format("{}: the matrix product's convolution sizes and planes must be positive", name));
    }
    if (config.blockRows != 4 && config.blockRows != VKFACE_GEMM_BLOCK) {
        return makeError(fmt::format("{}: the matrix product takes 4 or {} rows per invocation, not {}", name,
                                     VKFACE_GEMM_BLOCK, config.blockRows));
    }
    Gemm op;
    op.config_ = config;
    op.name_ = name;
    const kernels::GemmConstants constants{
        .A_MODE = static_cast<std::uint32_t>(config.a),
        .B_MODE = static_cast<std::uint32_t>(config.b),
        .C_MODE = static_cast<std::uint32_t>(config.c),
        .BIAS_MODE = static_cast<std::uint32_t>(config.bias),
        .RELU = config.relu,
        .ACCUMULATE = config.accumulate,
        .CIN = g.inChannels,
        .H_IN = g.inHeight,
        .W_IN = g.inWidth,
        .H_OUT = g.outHeight,
        .W_OUT = g.outWidth,
        .K_H = g.kernelH,
        .K_W = g.kernelW,
        .STRIDE_H = g.strideH,
        .STRIDE_W = g.strideW,
        .PAD_TOP = static_cast<std::int32_t>(g.padTop),
        .PAD_LEFT = static_cast<std::int32_t>(g.padLeft),
        .A_PLANE = config.aPlane,
        .C_PLANE = config.cPlane,
        .BLOCK_M = config.blockRows,
    };
    VKFACE_ASSIGN(op.pipeline_, ComputePipeline::create(device, {.kernel = "gemm",
                                                                 .constants = constants.values(),
                                                                 .bindings = storageBindings(4),
                                                                 .pushBytes = sizeof(kernels::GemmParams),
                                                                 .name = fmt::format("{} (gemm)", name)}));
    return op;
}

void Gemm::record(Recorder& recorder, GemmSize size, const GemmOperand& a, const GemmOperand& b,
                  const std::optional<TensorView>& bias, const GemmOperand& c) const {
    VKFACE_CHECK(size.m > 0 && size.n > 0 && size.k > 0);
    VKFACE_CHECK(bias.has_value() == (config_.bias != GemmBias::None));
    if (config_.a == GemmLayout::Dense) {
        checkDense(a, size.m, size.k);
    }
    if (config_.b == GemmLayout::Dense) {
        checkDense(b, size.k, size.n);
    }
    if (config_.c == GemmLayout::Dense) {
        checkDense(c, size.m, size.n);
    }
    DeviceContext& device = recorder.device();
    const BoundView ba = bindView(device, a.span), bb = bindView(device, b.span), bc = bindView(device, c.span);
    const BoundView bbias = bias ? bindView(device, *bias) : ba;
    if (bias) {
        VKFACE_CHECK(bias->shape.elements() >= (config_.bias == GemmBias::PerRow ? size.m : size.n));
    }
    const kernels::GemmParams params{
        .m = size.m,
        .n = size.n,
        .k = size.k,
        .aOffset = ba.view.offset,
        .aRowStride = a.rowStride,
        .aColStride = a.colStride,
        .bOffset = bb.view.offset,
        .bRowStride = b.rowStride,
        .bColStride = b.colStride,
        .cOffset = bc.view.offset,
        .cRowStride = c.rowStride,
        .biasOffset = bbias.view.offset,
    };
    const BufferBinding buffers[] = {ba.binding, bb.binding, bbias.binding, bc.binding};
    const std::uint32_t tilesN = (size.n + VKFACE_GEMM_TILE_N - 1) / VKFACE_GEMM_TILE_N;
    const std::uint32_t tileM = VKFACE_GEMM_LANES_Y * config_.blockRows;
    const std::uint32_t tilesM = (size.m + tileM - 1) / tileM;
    VKFACE_CHECK(tilesN <= device.limits().maxComputeWorkGroupCount[0] &&
                 tilesM <= device.limits().maxComputeWorkGroupCount[1]);
    const std::uint64_t outputs = std::uint64_t(size.m) * size.n;
    const std::uint64_t bytes =
        (std::uint64_t(size.m) * size.k + std::uint64_t(size.k) * size.n + outputs * (config_.accumulate ? 2 : 1)) * 4;
    recorder.dispatch(pipeline_, buffers, params, Groups{.x = tilesN, .y = tilesM, .z = 1},
                      {name_, "gemm", fmt::format("{}x{}x{}", size.m, size.n, size.k), 2 * outputs * size.k, bytes});
}

} // namespace vkface::ops

namespace vkface::ops {

std::uint32_t rowsPerBinding(const DeviceContext& device, std::uint64_t rowFloats, std::uint64_t maxBytes) {
    std::uint64_t limit = device.limits().maxStorageBufferRange;
    if (maxBytes != 0) {
        limit = std::min(limit, maxBytes);
    }
    // The binding starts at the row rounded down to the offset alignment: leave room for that.
    limit -= std::min<std::uint64_t>(limit, device.limits().minStorageBufferOffsetAlignment);
    const std::uint64_t rows = limit / (rowFloats * 4);
    VKFACE_CHECK(rows > 0);
    return static_cast<std::uint32_t>(std::min<std::uint64_t>(rows, UINT32_MAX));
}

} // namespace vkface::ops
