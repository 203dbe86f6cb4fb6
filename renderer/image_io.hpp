// Rendered images on the host, and writing them: PNG files and video files (OpenCV's encoders). Images are
// 8-bit, rows top to bottom, RGB (3 channels, sRGB-encoded) or gray (1 channel).
#pragma once

#include "core/result.hpp"

#include <cstdint>
#include <filesystem>
#include <memory>
#include <vector>

namespace vkface::renderer {

struct Image {
    std::uint32_t width = 0;
    std::uint32_t height = 0;
    std::uint32_t channels = 0; // 3 RGB or 1 gray
    std::vector<std::uint8_t> pixels;

    std::uint8_t at(std::uint32_t x, std::uint32_t y, std::uint32_t c = 0) const {
        return pixels[(std::size_t(y) * width + x) * channels + c];
    }
};

// Writes a PNG (the folder must exist). An Error says why the file could not be written.
Result<void> writePng(const std::filesystem::path& path, const Image& image);
// Reads a PNG as RGB (channels 3) or gray (channels 1).
Result<Image> readPng(const std::filesystem::path& path, std::uint32_t channels);

// How two images of the same size differ: per-channel absolute differences in 0..255.
struct ImageDifference {
    double meanAbs = 0;
    std::uint32_t maxAbs = 0;
    double fractionOver = 0; // of samples that differ by more than the threshold asked for
};
ImageDifference compareImages(const Image& a, const Image& b, std::uint32_t threshold);

// A video file written frame by frame. The container follows the extension: .avi (Motion JPEG), .mkv (FFV1,
// lossless) or .mp4 (MPEG-4 part 2). Every frame must have the size and channels of the first. Frames go to a
// temporary file beside the target (core/files.hpp), which close() moves into place: until then, and if the
// writing fails, a file already at the target is left as it was.
class VideoWriter {
public:
    static Result<VideoWriter> open(const std::filesystem::path& path, std::uint32_t width, std::uint32_t height,
                                    double fps);
    VideoWriter();
    VideoWriter(VideoWriter&&) noexcept;
    VideoWriter& operator=(VideoWriter&&) noexcept;
    ~VideoWriter();

    Result<void> write(const Image& frame);
    // Finishes the file and moves it into place; an Error if no frame was written. A writer destroyed without
    // close() removes its partial file.
    Result<void> close();
    std::uint64_t framesWritten() const { return frames_; }

private:
    struct State;
    std::unique_ptr<State> state_;
    std::filesystem::path path_;
    std::filesystem::path temporary_;
    std::uint32_t width_ = 0;
    std::uint32_t height_ = 0;
    std::uint64_t frames_ = 0;
};

} // namespace vkface::renderer
