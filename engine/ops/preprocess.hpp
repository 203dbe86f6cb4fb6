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
// The rectangle a crop reads: the whole frame for width 0.
Crop cropOf(const FrameLayout& frame, const Crop& crop);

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
    // An antialiased downscale in two passes, across each crop row and then down (half the taps of one pass
    // for the paper's inputs), where the crop has at most maxCropRows rows: the op keeps a buffer of that many
    // filtered rows. Other crops take one pass.
    bool twoPass = true;
    std::uint32_t maxCropRows = 1080;
    // The first of two passes with its taps unrolled, for crops that need at most this many per output
    // (rowTapsFor; the rest take the loop): give it the camera's crop where that is known when the op is made.
    // 0: the loop only.
    std::uint32_t rowTaps = 0;
    // The second pass likewise, for crops that need at most this many rows per output (rowTapsFor of the crop's
    // height and outHeight). 0: the loop only.
    std::uint32_t columnTaps = 0;
};
// Taps across one output of an antialiased downscale of cropWidth pixels to outWidth (an upper bound, as the
// kernel counts them).
std::uint32_t rowTapsFor(std::uint32_t cropWidth, std::uint32_t outWidth);

class Preprocess {
public:
    static Result<Preprocess> create(DeviceContext& device, const PreprocessConfig& config, std::string_view name);

    // Checks a frame and crop against this op; the error says what does not fit.
    Result<void> check(const FrameLayout& frame, const Crop& crop, VkDeviceSize frameBufferBytes) const;
    // Writes item `output` (a 1 x outChannels x outHeight x outWidth view) from the frame in `frame`.
    // The crop and normalisation are recorded with the dispatch. check() them first. In two passes, the
    // recording adds barriers around the first (its row buffer is reused by every recording of the op).
    void record(Recorder& recorder, VkBuffer frameBuffer, const FrameLayout& frame, const Crop& crop,
                const Normalization& norm, const TensorView& output, VkDeviceSize frameBufferBytes = 0) const;

    // Several preprocessings (a camera's two scales), their first passes together between the same two barriers,
    // then their second passes: two barriers where each op on its own takes two. An op that appears more than
    // once starts a new round (its row buffer is its own).
    struct Job {
        const Preprocess* op = nullptr;
        VkBuffer frameBuffer = VK_NULL_HANDLE;
        FrameLayout frame;
        Crop crop;
        Normalization norm;
        TensorView output;
        // The frame buffer's size where known (0: not): the unrolled first pass reads the frame 16 bytes a fetch
        // where the buffer holds the frame's last byte rounded up to a whole 16-byte texel, else 4.
        VkDeviceSize frameBufferBytes = 0;
    };
    static void record(Recorder& recorder, std::span<const Job> jobs);

    // Whether a frame and crop take two passes.
    bool twoPasses(const FrameLayout& frame, const Crop& crop) const;
    // Whether their first pass runs with its taps unrolled (config.rowTaps), where the frame is read as the
    // config says (a frame too large for a texel view takes the loop).
    bool unrolledRows(const FrameLayout& frame, const Crop& crop) const;
    // Whether their second pass runs with its taps unrolled (config.columnTaps).
    bool unrolledColumns(const FrameLayout& frame, const Crop& crop) const;
    // Whether that unrolled pass reads 16-byte texels: through texel views (config.texelFrame, a frame that
    // fits one), from a buffer of frameBufferBytes that holds the frame's end rounded up to a whole texel.
    bool quadRows(const FrameLayout& frame, const Crop& crop, VkDeviceSize frameBufferBytes,
                  const DeviceContext& device) const;

    const PreprocessConfig& config() const { return config_; }
    Shape outputShape() const { return {1, config_.outChannels, config_.outHeight, config_.outWidth}; }

private:
    // The pass (0: the whole filter in one, else 1 or 2) of one job.
    void recordPass(Recorder& recorder, const Job& job, std::uint32_t pass) const;

    PreprocessConfig config_;
    std::string name_;
    // [pass][reads the frame through an 8-bit texel view (config.texelFrame), or as 32-bit words]; pass 0
    // does the whole filter, 1 and 2 its two halves (made where config.antialias and config.twoPass).
    ComputePipeline pipelines_[3][2];
    ComputePipeline unrolledRows_[2]; // pass 1 with config.rowTaps taps unrolled: only [config.texelFrame]
    ComputePipeline quadRows_;        // the same reading 16-byte texels (Job::frameBufferBytes; config.texelFrame)
    ComputePipeline unrolledColumns_; // pass 2 with config.columnTaps taps unrolled
    Buffer rows_;         // pass 1's filtered rows: maxCropRows x outWidth vec4 (a placeholder without two passes)
    TexelView rowTexels_; // pass 2 reads them as RGBA32F texels
};

} // namespace vkface::ops
