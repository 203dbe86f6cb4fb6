#include "engine/ops/preprocess.hpp"

#include <algorithm>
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

namespace {
Result<ComputePipeline> createPipeline(DeviceContext& device, const kernels::PreprocessConstants& constants,
                                       const std::string& label) {
    using enum BindingKind;
    return ComputePipeline::create(device,
                                   {.kernel = "preprocess",
                                    .constants = constants.values(),
                                    // frame, output, frame texels, rows, row texels, frame words, quads
                                    .bindings = {StorageBuffer, StorageBuffer, UniformTexelBuffer, StorageBuffer,
                                                 UniformTexelBuffer, UniformTexelBuffer, UniformTexelBuffer},
                                    .pushBytes = sizeof(kernels::PreprocessParams),
                                    .name = label});
}
} // namespace

Result<Preprocess> Preprocess::create(DeviceContext& device, const PreprocessConfig& config, std::string_view name) {
    if (config.outWidth == 0 || config.outHeight == 0 || (config.outChannels != 1 && config.outChannels != 3)) {
        return makeError(fmt::format("'{}': the network input must be at least 1x1 with 1 or 3 channels", name));
    }
    if (config.twoPass && config.maxCropRows == 0) {
        return makeError(fmt::format("'{}': two passes need room for at least one crop row", name));
    }
    Preprocess op;
    op.config_ = config;
    op.name_ = name;
    const bool twoPass = config.antialias && config.twoPass;
    const std::uint64_t rowTexels = twoPass ? std::uint64_t(config.maxCropRows) * config.outWidth : 1;
    if (!TexelView::fits(device, rowTexels * 16)) {
        return makeError(fmt::format("'{}': {} crop rows of {} outputs do not fit one texel view on this device; "
                                     "lower maxCropRows",
                                     name, config.maxCropRows, config.outWidth));
    }
    VKFACE_ASSIGN(op.rows_, Buffer::create(device, rowTexels * 16, kStorageUsage, MemoryUse::Device,
                                           fmt::format("{} rows", name)));
    VKFACE_ASSIGN(op.rowTexels_, TexelView::create(device, op.rows_, VK_FORMAT_R32G32B32A32_SFLOAT,
                                                   fmt::format("{} rows (texels)", name)));
    const kernels::PreprocessConstants constants{.OUT_W = config.outWidth,
                                                 .OUT_H = config.outHeight,
                                                 .OUT_C = config.outChannels,
                                                 .FORMAT = static_cast<std::uint32_t>(config.format),
                                                 .ANTIALIAS = config.antialias};
    // Both readings, so that one frame too large for a texel view does not need a new pipeline. Pass 2 does
    // not read the frame: one pipeline.
    for (std::uint32_t pass = 0; pass < (twoPass ? 3u : 1u); ++pass) {
        for (const bool texel : {false, true}) {
            if (texel && (!config.texelFrame || pass == 2)) {
                continue;
            }
            kernels::PreprocessConstants c = constants;
            c.TEXEL_FRAME = texel;
            c.PASS = pass;
            const std::string label =
                fmt::format("{} (preprocess{})", name, pass == 0 ? "" : fmt::format(", pass {}", pass));
            VKFACE_ASSIGN(op.pipelines_[pass][texel], createPipeline(device, c, label));
            if (pass == 2 && config.columnTaps > 0) {
                kernels::PreprocessConstants columns = c;
                columns.COLUMN_TAPS = config.columnTaps;
                VKFACE_ASSIGN(op.unrolledColumns_,
                              createPipeline(device, columns,
                                             fmt::format("{} (preprocess, pass 2, {} taps)", name, config.columnTaps)));
            }
            // The unrolled first pass only for the reading the op is configured for; the other takes the loop.
            if (pass == 1 && config.rowTaps > 0 && texel == config.texelFrame) {
                c.ROW_TAPS = config.rowTaps;
                VKFACE_ASSIGN(
                    op.unrolledRows_[texel],
                    createPipeline(device, c, fmt::format("{} (preprocess, pass 1, {} taps)", name, config.rowTaps)));
                if (texel) {
                    c.QUAD_FRAME = true;
                    VKFACE_ASSIGN(op.quadRows_,
                                  createPipeline(device, c,
                                                 fmt::format("{} (preprocess, pass 1, {} taps, 16-byte fetches)", name,
                                                             config.rowTaps)));
                }
            }
        }
    }
    return op;
}

std::uint32_t rowTapsFor(std::uint32_t cropWidth, std::uint32_t outWidth) {
    // A triangle of half-width s = cropWidth / outWidth spans at most floor(2 s) + 1 whole pixels; one more
    // for the kernel's float rounding of its ends.
    return outWidth == 0 ? 0 : static_cast<std::uint32_t>(2ull * cropWidth / outWidth + 2);
}

Crop cropOf(const FrameLayout& frame, const Crop& crop) {
    return crop.width == 0 ? Crop{0, 0, frame.width, frame.height} : crop;
}

bool Preprocess::unrolledRows(const FrameLayout& frame, const Crop& crop) const {
    return config_.rowTaps > 0 && twoPasses(frame, crop) &&
           rowTapsFor(cropOf(frame, crop).width, config_.outWidth) <= config_.rowTaps;
}

bool Preprocess::unrolledColumns(const FrameLayout& frame, const Crop& crop) const {
    return config_.columnTaps > 0 && twoPasses(frame, crop) &&
           rowTapsFor(cropOf(frame, crop).height, config_.outHeight) <= config_.columnTaps;
}

bool Preprocess::quadRows(const FrameLayout& frame, const Crop& crop, VkDeviceSize frameBufferBytes,
                          const DeviceContext& device) const {
    if (!unrolledRows(frame, crop) || !config_.texelFrame || !byteViewFits(device, frame.bytes())) {
        return false;
    }
    const std::uint64_t end = std::uint64_t(frame.byteOffset) + frame.bytes();
    return (end + 15) / 16 * 16 <= frameBufferBytes;
}

bool Preprocess::twoPasses(const FrameLayout& frame, const Crop& crop) const {
    const Crop c = cropOf(frame, crop);
    return config_.antialias && config_.twoPass && (c.width > config_.outWidth || c.height > config_.outHeight) &&
           c.height <= config_.maxCropRows;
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
    const Crop c = cropOf(frame, crop);
    const std::uint32_t cw = c.width, ch = c.height;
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
                        const Normalization& norm, const TensorView& output, VkDeviceSize frameBufferBytes) const {
    const Job job{this, frameBuffer, frame, crop, norm, output, frameBufferBytes};
    record(recorder, std::span(&job, 1));
}

void Preprocess::record(Recorder& recorder, std::span<const Job> jobs) {
    for (std::size_t begin = 0; begin < jobs.size();) {
        // A round: jobs up to the next repeat of an op.
        std::size_t end = begin + 1;
        while (end < jobs.size() && std::none_of(jobs.begin() + begin, jobs.begin() + end,
                                                 [&](const Job& j) { return j.op == jobs[end].op; })) {
            ++end;
        }
        const std::span<const Job> round = jobs.subspan(begin, end - begin);
        auto twoPass = [](const Job& j) { return j.op->twoPasses(j.frame, j.crop); };
        for (const Job& j : round) {
            if (!twoPass(j)) {
                j.op->recordPass(recorder, j, 0);
            }
        }
        if (std::any_of(round.begin(), round.end(), twoPass)) {
            recorder.computeBarrier(); // an earlier recording of these ops may still be reading their rows
            for (const Job& j : round) {
                if (twoPass(j)) {
                    j.op->recordPass(recorder, j, 1);
                }
            }
            recorder.computeBarrier();
            for (const Job& j : round) {
                if (twoPass(j)) {
                    j.op->recordPass(recorder, j, 2);
                }
            }
        }
        begin = end;
    }
}

void Preprocess::recordPass(Recorder& recorder, const Job& job, std::uint32_t pass) const {
    const FrameLayout& frame = job.frame;
    const Crop& crop = job.crop;
    const Normalization& norm = job.norm;
    const TensorView& output = job.output;
    const VkBuffer frameBuffer = job.frameBuffer;
    VKFACE_CHECK(output.shape == outputShape() && output.fitsBuffer());
    const Crop c = cropOf(frame, crop);
    kernels::PreprocessParams params{};
    params.frameByteOffset = frame.byteOffset;
    params.frameWidth = frame.width;
    params.frameHeight = frame.height;
    params.frameRowBytes = frame.stride();
    params.cropX = c.x;
    params.cropY = c.y;
    params.cropWidth = c.width;
    params.cropHeight = c.height;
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
    const Recorder::ByteView words = recorder.byteView(frameBuffer, texel ? frame.byteOffset : 0, texel ? end : 4, 4);
    // The 16-byte texels only for the pass that reads them (the words view stands in, not read, otherwise).
    const bool quads = pass == 1 && quadRows(frame, crop, job.frameBufferBytes, recorder.device());
    const Recorder::ByteView quadView = quads ? recorder.byteView(frameBuffer, frame.byteOffset, end, 16) : words;
    if (texel) {
        params.frameByteOffset = bytes.first;
        params.frameWordsOffset = quads ? quadView.first : words.first;
    }
    const BufferBinding buffers[] = {{frameBuffer, 0, VK_WHOLE_SIZE},
                                     out.binding,
                                     bytes.binding,
                                     bind(rows_),
                                     bind(rowTexels_),
                                     words.binding,
                                     quadView.binding};
    const std::uint64_t pixels = std::uint64_t(config_.outWidth) * config_.outHeight;
    const std::uint32_t bpp = bytesPerPixel(frame.format);
    const std::string shapes = fmt::format("{}x{} frame -> {}", frame.width, frame.height, toString(output.shape));
    if (pass == 0) {
        recorder.dispatch(pipelines_[0][texel], buffers, params, groupsFor(pixels, VKFACE_WG_PREPROCESS),
                          {name_, "preprocess", shapes, pixels * config_.outChannels * 12,
                           pixels * (4 * bpp + 4 * config_.outChannels)});
        return;
    }
    // Taps per output along each axis, for the profile's counts: about twice the scale.
    const std::uint64_t rowsFiltered = std::uint64_t(config_.outWidth) * params.cropHeight;
    const std::uint64_t tapsX = 2 * (params.cropWidth + config_.outWidth - 1) / config_.outWidth + 1;
    const std::uint64_t tapsY = 2 * (params.cropHeight + config_.outHeight - 1) / config_.outHeight + 1;
    if (pass == 1) {
        recorder.dispatch(
            quads ? quadRows_
                  : (unrolledRows(frame, crop) && unrolledRows_[texel].pipeline() ? unrolledRows_[texel]
                                                                                  : pipelines_[1][texel]),
            buffers, params, groupsFor(rowsFiltered, VKFACE_WG_PREPROCESS),
            {name_ + " (rows)", "preprocess (rows)",
             fmt::format("{}x{} frame -> {}x{} rows", frame.width, frame.height, config_.outWidth, params.cropHeight),
             rowsFiltered * tapsX * 8, std::uint64_t(params.cropWidth) * params.cropHeight * bpp + rowsFiltered * 16});
        return;
    }
    recorder.dispatch(
        unrolledColumns(frame, crop) ? unrolledColumns_ : pipelines_[2][0], buffers, params,
        groupsFor(pixels, VKFACE_WG_PREPROCESS),
        {name_, "preprocess", shapes, pixels * tapsY * 8, rowsFiltered * 16 + pixels * 4 * config_.outChannels});
}

} // namespace vkface::ops
