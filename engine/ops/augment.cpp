#include "engine/ops/augment.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

namespace vkface::ops {

namespace {
// [0, 1) from the generator's top 53 bits: the same numbers on every standard library.
double uniform01(std::mt19937_64& rng) {
    return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}
double symmetric(std::mt19937_64& rng, double range) {
    return (2.0 * uniform01(rng) - 1.0) * range;
}
} // namespace

std::vector<AugmentParams> drawAugment(std::mt19937_64& rng, std::uint32_t samples, std::uint32_t framesPerSample,
                                       const AugmentRanges& ranges) {
    VKFACE_CHECK(framesPerSample > 0 && ranges.scale > -1.0f);
    std::vector<AugmentParams> items(std::size_t(samples) * framesPerSample);
    for (std::uint32_t s = 0; s < samples; ++s) {
        AugmentParams shared;
        shared.withinField = false;
        shared.shiftX = static_cast<float>(symmetric(rng, ranges.shift));
        shared.shiftY = static_cast<float>(symmetric(rng, ranges.shift));
        shared.rotation = static_cast<float>(symmetric(rng, ranges.rotation));
        shared.scale = static_cast<float>(std::exp(symmetric(rng, std::log1p(ranges.scale))));
        shared.brightness = static_cast<float>(symmetric(rng, ranges.brightness));
        shared.contrast = static_cast<float>(1.0 + symmetric(rng, ranges.contrast));
        shared.noise = static_cast<float>(uniform01(rng) * ranges.noise);
        for (std::uint32_t k = 0; k < framesPerSample; ++k) {
            AugmentParams p = shared;
            p.seed = static_cast<std::uint32_t>(rng() >> 32);
            items[std::size_t(k) * samples + s] = p;
        }
    }
    return items;
}

kernels::AugmentItem augmentItem(const AugmentConfig& config, std::uint32_t frame, const AugmentParams& params) {
    const double fw = config.field.width, fh = config.field.height;
    // Frame pixels per output pixel along the output axes.
    const double kx = params.scale * fw / config.outWidth, ky = params.scale * fh / config.outHeight;
    const double c = std::cos(params.rotation), s = std::sin(params.rotation);
    // frame point = centre + R (diag(kx, ky) (o - outCentre)), o in output pixel coordinates.
    const double cx = config.field.x + fw / 2 + params.shiftX * fw, cy = config.field.y + fh / 2 + params.shiftY * fh;
    const double m00 = c * kx, m01 = -s * ky, m10 = s * kx, m11 = c * ky;
    const double halfW = config.outWidth / 2.0, halfH = config.outHeight / 2.0;
    // As Preprocess: a triangle as wide as the downscale, or bilinear's (half-width 1) where it enlarges.
    const double supportX = std::max(kx, 1.0), supportY = std::max(ky, 1.0);
    kernels::AugmentItem item{};
    item.frame = frame;
    item.seed = kernels::augmentHash(params.seed);
    item.m00 = static_cast<float>(m00);
    item.m01 = static_cast<float>(m01);
    item.m02 = static_cast<float>(cx - (m00 * halfW + m01 * halfH));
    item.m10 = static_cast<float>(m10);
    item.m11 = static_cast<float>(m11);
    item.m12 = static_cast<float>(cy - (m10 * halfW + m11 * halfH));
    item.cosR = static_cast<float>(c);
    item.sinR = static_cast<float>(s);
    item.invSupportX = static_cast<float>(1.0 / supportX);
    item.invSupportY = static_cast<float>(1.0 / supportY);
    item.extentX = static_cast<float>(std::abs(c) * supportX + std::abs(s) * supportY);
    item.extentY = static_cast<float>(std::abs(s) * supportX + std::abs(c) * supportY);
    const Crop clip = params.withinField ? config.field : Crop{0, 0, config.frameWidth, config.frameHeight};
    item.clipX0 = static_cast<float>(clip.x);
    item.clipY0 = static_cast<float>(clip.y);
    item.clipX1 = static_cast<float>(clip.x + clip.width - 1);
    item.clipY1 = static_cast<float>(clip.y + clip.height - 1);
    item.brightness = params.brightness;
    item.contrast = params.contrast;
    item.noise = params.noise;
    return item;
}

Result<Augment> Augment::create(DeviceContext& device, const AugmentConfig& config, std::string_view name) {
    if (config.format != PixelFormat::Rgb8 && config.format != PixelFormat::Gray8) {
        return makeError(
            fmt::format("'{}': augmentation reads the dataset's stored frames, RGB or gray (8 bits)", name));
    }
    if (config.frameWidth == 0 || config.frameHeight == 0 || config.outWidth == 0 || config.outHeight == 0) {
        return makeError(fmt::format("'{}': the stored frames ({}x{}) and the output ({}x{}) must not be empty", name,
                                     config.frameWidth, config.frameHeight, config.outWidth, config.outHeight));
    }
    const Crop& f = config.field;
    if (f.width == 0 || f.height == 0 || std::uint64_t(f.x) + f.width > config.frameWidth ||
        std::uint64_t(f.y) + f.height > config.frameHeight) {
        return makeError(fmt::format("'{}': the field {}x{} at ({}, {}) does not lie inside the {}x{} stored frame",
                                     name, f.width, f.height, f.x, f.y, config.frameWidth, config.frameHeight));
    }
    if (config.maxItems == 0) {
        return makeError(fmt::format("'{}': room for at least one item is needed", name));
    }
    Augment op;
    op.config_ = config;
    op.name_ = name;
    for (const bool texel : {false, true}) {
        if (texel && !config.texelFrames) {
            continue;
        }
        const kernels::AugmentConstants constants{.OUT_W = config.outWidth,
                                                  .OUT_H = config.outHeight,
                                                  .CHANNELS = op.channels(),
                                                  .FRAME_W = config.frameWidth,
                                                  .FRAME_H = config.frameHeight,
                                                  .TEXEL_FRAMES = texel};
        using enum BindingKind;
        VKFACE_ASSIGN(
            op.pipelines_[texel],
            ComputePipeline::create(
                device, {.kernel = "augment",
                         .constants = constants.values(),
                         // frames, items, output 0, output 1, frames as texels
                         .bindings = {StorageBuffer, StorageBuffer, StorageBuffer, StorageBuffer, UniformTexelBuffer},
                         .pushBytes = sizeof(kernels::AugmentPush),
                         .name = fmt::format("{} (augment{})", name, texel ? "" : ", storage frames")}));
    }
    VKFACE_ASSIGN(op.itemBuffer_, Buffer::create(device, std::uint64_t(config.maxItems) * sizeof(kernels::AugmentItem),
                                                 kStorageUsage, MemoryUse::Device, fmt::format("{} items", name)));
    VKFACE_ASSIGN(op.placeholder_,
                  Buffer::create(device, 16, kStorageUsage, MemoryUse::Device, fmt::format("{} (no output)", name)));
    op.device_ = &device;
    return op;
}

Result<void> Augment::setItems(std::span<const std::uint32_t> frames, std::span<const AugmentParams> params) {
    if (frames.size() != params.size()) {
        return makeError(fmt::format("'{}': {} frame indices for {} items' parameters: give one each", name_,
                                     frames.size(), params.size()));
    }
    if (params.size() > config_.maxItems) {
        return makeError(fmt::format("'{}' holds at most {} items, got {}: create it with a larger maxItems", name_,
                                     config_.maxItems, params.size()));
    }
    std::vector<kernels::AugmentItem> items;
    items.reserve(params.size());
    std::uint32_t maxFrame = 0;
    for (std::size_t i = 0; i < params.size(); ++i) {
        const AugmentParams& p = params[i];
        const bool finite = std::isfinite(p.shiftX) && std::isfinite(p.shiftY) && std::isfinite(p.rotation) &&
                            std::isfinite(p.scale) && std::isfinite(p.brightness) && std::isfinite(p.contrast) &&
                            std::isfinite(p.noise);
        if (!finite || p.scale <= 0.0f || p.contrast < 0.0f || p.noise < 0.0f) {
            return makeError(fmt::format("'{}': item {} has shift ({}, {}), rotation {}, scale {}, brightness {}, "
                                         "contrast {}, noise {}: all must be finite, the scale above 0 and the "
                                         "contrast and noise at least 0",
                                         name_, i, p.shiftX, p.shiftY, p.rotation, p.scale, p.brightness, p.contrast,
                                         p.noise));
        }
        items.push_back(augmentItem(config_, frames[i], p));
        maxFrame = std::max(maxFrame, frames[i]);
    }
    // The kernel reads every frame through one storage binding.
    const std::uint64_t frameEnd = (std::uint64_t(maxFrame) + 1) * frameBytes();
    if (!items.empty() && frameEnd > device_->limits().maxStorageBufferRange) {
        return makeError(fmt::format("'{}': frame {} ends {} bytes into the frame buffer, past the {} one binding of "
                                     "this device addresses: give each batch its frames in a buffer of their own",
                                     name_, maxFrame, frameEnd, device_->limits().maxStorageBufferRange));
    }
    VKFACE_TRY(uploadBytes(*device_, itemBuffer_, 0, std::as_bytes(std::span(items))));
    items_ = static_cast<std::uint32_t>(items.size());
    maxFrame_ = maxFrame;
    return {};
}

void Augment::record(Recorder& recorder, VkBuffer frameBuffer, VkDeviceSize frameBufferBytes,
                     std::span<const TensorView> outputs) const {
    VKFACE_CHECK(!outputs.empty() && outputs.size() <= kMaxOutputs);
    const std::uint32_t batch = outputs[0].shape.n;
    for (const TensorView& out : outputs) {
        VKFACE_CHECK(out.shape == outputShape(batch) && out.fitsBuffer());
    }
    const std::uint32_t items = static_cast<std::uint32_t>(outputs.size()) * batch;
    VKFACE_CHECK(batch > 0 && items <= items_);
    // The frames the items read, in whole 32-bit words (the kernel reads words).
    const VkDeviceSize frameRange = ((std::uint64_t(maxFrame_) + 1) * frameBytes() + 3) / 4 * 4;
    VKFACE_CHECK(frameRange <= frameBufferBytes);
    const BoundView out0 = bindView(recorder.device(), outputs[0]);
    const BoundView out1 = outputs.size() > 1 ? bindView(recorder.device(), outputs[1]) : out0;
    const kernels::AugmentPush push{.batch = batch,
                                    .outOffset0 = out0.view.offset,
                                    .outBatchStride0 = out0.view.batchStride,
                                    .outOffset1 = out1.view.offset,
                                    .outBatchStride1 = out1.view.batchStride};
    // The reading not taken still binds a word of the frames: the kernel declares both bindings.
    const bool texel = config_.texelFrames && byteViewFits(recorder.device(), frameRange);
    const Recorder::ByteView words = recorder.byteView(frameBuffer, 0, texel ? frameRange : 4, 4);
    const BufferBinding buffers[] = {{frameBuffer, 0, texel ? 4 : frameRange},
                                     {itemBuffer_.handle(), 0, std::uint64_t(items) * sizeof(kernels::AugmentItem)},
                                     out0.binding,
                                     outputs.size() > 1 ? out1.binding : bind(placeholder_),
                                     words.binding};
    const std::uint64_t pixels = std::uint64_t(config_.outWidth) * config_.outHeight;
    // About (2 extent)^2 taps per output pixel, each a weight (about 12 operations) and a multiply-add per channel.
    const kernels::AugmentItem typical = augmentItem(config_, 0, AugmentParams{});
    const std::uint64_t taps =
        std::uint64_t(std::ceil(2 * typical.extentX)) * std::uint64_t(std::ceil(2 * typical.extentY));
    recorder.dispatch(pipelines_[texel], buffers, push, groupsFor(pixels, VKFACE_WG_TRAIN, items),
                      {name_, "augment",
                       fmt::format("{} x {}x{} frames -> {} x {}", items, config_.frameWidth, config_.frameHeight,
                                   outputs.size(), toString(outputs[0].shape)),
                       items * pixels * taps * (12 + 2 * channels()),
                       items * (pixels * channels() * 4 + sizeof(kernels::AugmentItem)) + items * frameBytes()});
}

} // namespace vkface::ops
