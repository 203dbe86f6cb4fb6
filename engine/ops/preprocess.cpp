#include "engine/ops/preprocess.hpp"

#include <fmt/format.h>

namespace vkface::ops {

std::uint32_t bytesPerPixel(PixelFormat f) {
    switch (f) {
    case PixelFormat::Gray8:
        return 1;
    case PixelFormat::Rgb8:
    case PixelFormat::Bgr8:
        return 3;
    case PixelFormat::Rgba8:
    case PixelFormat::Bgra8:
        return 4;
    }
    return 0;
}

std::uint64_t FrameLayout::bytes() const {
    return height == 0 ? 0 : std::uint64_t(stride()) * (height - 1) + std::uint64_t(width) * bytesPerPixel(format);
}

Result<Preprocess> Preprocess::create(DeviceContext& device, const PreprocessConfig& config, std::string_view name) {
    if (config.outWidth == 0 || config.outHeight == 0 || (config.outChannels != 1 && config.outChannels != 3)) {
        return makeError(fmt::format("'{}': the network input must be at least 1x1 with 1 or 3 channels", name));
    }
    Preprocess op;
    op.config_ = config;
    op.name_ = name;
    const std::vector<std::uint32_t> constants = {config.outWidth, config.outHeight, config.outChannels,
                                                  static_cast<std::uint32_t>(config.format),
                                                  config.antialias ? 1u : 0u};
    // Both readings, so that one frame too large for a texel view does not need a new pipeline.
    for (const bool texel : {false, true}) {
        std::vector<std::uint32_t> c = constants;
        c.push_back(texel ? 1u : 0u);
        ComputePipeline& pipeline = texel ? op.texelPipeline_ : op.pipeline_;
        VKFACE_ASSIGN(pipeline, ComputePipeline::create(device, {"preprocess", c, 3, sizeof(kernels::PreprocessParams),
                                                                 fmt::format("{} (preprocess)", name), 0, 1u << 2}));
        if (!config.texelFrame) {
            break;
        }
    }
    return op;
}

Result<void> Preprocess::check(const FrameLayout& frame, const Crop& crop, VkDeviceSize frameBufferBytes) const {
    if (frame.format != config_.format) {
        return makeError(fmt::format("'{}' expects frames in pixel format {}, got {}", name_,
                                     static_cast<std::uint32_t>(config_.format),
                                     static_cast<std::uint32_t>(frame.format)));
    }
    if (frame.width == 0 || frame.height == 0) {
        return makeError(fmt::format("'{}': the frame is empty ({}x{})", name_, frame.width, frame.height));
    }
    if (frame.stride() < frame.width * bytesPerPixel(frame.format)) {
        return makeError(fmt::format("'{}': a row stride of {} bytes is shorter than a row of {} pixels", name_,
                                     frame.stride(), frame.width));
    }
    const std::uint32_t cw = crop.width ? crop.width : frame.width;
    const std::uint32_t ch = crop.width ? crop.height : frame.height;
    if (cw == 0 || ch == 0 || std::uint64_t(crop.x) + cw > frame.width || std::uint64_t(crop.y) + ch > frame.height) {
        return makeError(fmt::format("'{}': the crop {}x{} at ({}, {}) does not lie inside the {}x{} frame", name_, cw,
                                     ch, crop.x, crop.y, frame.width, frame.height));
    }
    const std::uint64_t end = (std::uint64_t(frame.byteOffset) + frame.bytes() + 3) / 4 * 4;
    if (end > frameBufferBytes) {
        return makeError(
            fmt::format("'{}': the frame needs {} bytes but its buffer holds {}", name_, end, frameBufferBytes));
    }
    return {};
}

void Preprocess::record(Recorder& recorder, VkBuffer frameBuffer, const FrameLayout& frame, const Crop& crop,
                        const Normalization& norm, const TensorView& output) const {
    VKFACE_CHECK(output.shape == outputShape() && output.fitsBuffer());
    const bool whole = crop.width == 0;
    kernels::PreprocessParams params{};
    params.frameByteOffset = frame.byteOffset;
    params.frameWidth = frame.width;
    params.frameHeight = frame.height;
    params.frameRowBytes = frame.stride();
    params.cropX = whole ? 0 : crop.x;
    params.cropY = whole ? 0 : crop.y;
    params.cropWidth = whole ? frame.width : crop.width;
    params.cropHeight = whole ? frame.height : crop.height;
    params.mean0 = norm.mean[0];
    params.mean1 = norm.mean[1];
    params.mean2 = norm.mean[2];
    params.invStd0 = 1.0f / norm.std[0];
    params.invStd1 = 1.0f / norm.std[1];
    params.invStd2 = 1.0f / norm.std[2];
    const BoundView out = bindView(recorder.device(), output);
    params.outOffset = out.view.offset;
    const std::uint64_t end = std::uint64_t(frame.byteOffset) + frame.bytes();
    const bool texel = config_.texelFrame && byteViewFits(recorder.device(), frame.bytes());
    // The storage reading still binds a (one-byte) view: the kernel declares the binding either way.
    const Recorder::ByteView bytes = recorder.byteView(frameBuffer, texel ? frame.byteOffset : 0, texel ? end : 1);
    if (texel) {
        params.frameByteOffset = bytes.first;
    }
    const BufferBinding buffers[] = {{frameBuffer, 0, VK_WHOLE_SIZE}, out.binding, bytes.binding};
    const std::uint64_t pixels = std::uint64_t(config_.outWidth) * config_.outHeight;
    recorder.dispatch(
        texel ? texelPipeline_ : pipeline_, buffers, params, groupsFor(pixels, VKFACE_WG_PREPROCESS),
        {name_, "preprocess", fmt::format("{}x{} frame -> {}", frame.width, frame.height, toString(output.shape)),
         pixels * config_.outChannels * 12, pixels * (4 * bytesPerPixel(frame.format) + 4 * config_.outChannels)});
}

} // namespace vkface::ops
