// Camera frame -> network input, on the device: an 8-bit frame (gray, RGB, BGR, RGBA or BGRA; any row
// stride) is cropped, resized bilinearly (optionally antialiased for downscaling) and normalised into one
// batch item of an NCHW float tensor. Colour outputs are RGB planes; gray output from colour is BT.601 luma.
#pragma once

#include "engine/recorder.hpp"
#include "kernels/config.h"

namespace vkface::ops {

enum class PixelFormat : std::uint32_t {
    Gray8 = VKFACE_PIXELS_GRAY8,
    Rgb8 = VKFACE_PIXELS_RGB8,
    Bgr8 = VKFACE_PIXELS_BGR8,
    Rgba8 = VKFACE_PIXELS_RGBA8,
    Bgra8 = VKFACE_PIXELS_BGRA8,
};
std::uint32_t bytesPerPixel(PixelFormat f);

struct FrameLayout {
    PixelFormat format = PixelFormat::Rgb8;
    std::uint32_t width = 0, height = 0;
    std::uint32_t rowBytes = 0;   // 0: width * bytesPerPixel
    std::uint32_t byteOffset = 0; // where the frame starts in its buffer
    std::uint64_t bytes() const;  // bytes the frame spans from byteOffset
    std::uint32_t stride() const { return rowBytes ? rowBytes : width * bytesPerPixel(format); }
};

struct Crop {
    std::uint32_t x = 0, y = 0, width = 0, height = 0; // whole pixels; width 0 means the whole frame
};

// out = (value / 255 - mean[c]) / std[c], per output channel (R, G, B; or the one gray channel).
struct Normalization {
    float mean[3] = {0.0f, 0.0f, 0.0f};
    float std[3] = {1.0f, 1.0f, 1.0f};
};

struct PreprocessConfig {
    PixelFormat format = PixelFormat::Rgb8;
    std::uint32_t outWidth = 1, outHeight = 1;
    std::uint32_t outChannels = 3; // 3 (RGB) or 1 (gray)
    bool antialias = false;
    // Read the frame through an 8-bit texel view where it fits one (faster on CPU drivers), else as words.
    bool texelFrame = true;
};

class Preprocess {
public:
    static Result<Preprocess> create(DeviceContext& device, const PreprocessConfig& config, std::string_view name);

    // Checks a frame and crop against this op; the error says what does not fit.
    Result<void> check(const FrameLayout& frame, const Crop& crop, VkDeviceSize frameBufferBytes) const;
    // Writes item `output` (a 1 x outChannels x outHeight x outWidth view) from the frame in `frame`.
    // The crop and normalisation are recorded with the dispatch. check() them first.
    void record(Recorder& recorder, VkBuffer frameBuffer, const FrameLayout& frame, const Crop& crop,
                const Normalization& norm, const TensorView& output) const;

    const PreprocessConfig& config() const { return config_; }
    Shape outputShape() const { return {1, config_.outChannels, config_.outHeight, config_.outWidth}; }

private:
    PreprocessConfig config_;
    std::string name_;
    ComputePipeline pipeline_;      // reads the frame as 32-bit words
    ComputePipeline texelPipeline_; // reads it through an 8-bit texel view (config.texelFrame)
};

} // namespace vkface::ops
