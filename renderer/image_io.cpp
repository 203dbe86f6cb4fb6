#include "renderer/image_io.hpp"

#include "core/files.hpp"
#include "core/image_file.hpp"

#include <exception>
#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <cstdlib>

namespace vkface::renderer {

namespace {

// OpenCV stores colour as BGR.
cv::Mat toBgr(const Image& image) {
    VKFACE_CHECK(image.channels == 1 || image.channels == 3);
    VKFACE_CHECK(image.pixels.size() == std::size_t(image.width) * image.height * image.channels);
    const cv::Mat view(static_cast<int>(image.height), static_cast<int>(image.width),
                       image.channels == 3 ? CV_8UC3 : CV_8UC1, const_cast<std::uint8_t*>(image.pixels.data()));
    cv::Mat out;
    if (image.channels == 3) {
        cv::cvtColor(view, out, cv::COLOR_RGB2BGR);
    } else {
        out = view.clone();
    }
    return out;
}

std::string lowerExtension(const std::filesystem::path& path) {
    std::string ext = path.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    return ext;
}

} // namespace

Result<void> writePng(const std::filesystem::path& path, const Image& image) {
    return writeImageFile(path, toBgr(image));
}

Result<Image> readPng(const std::filesystem::path& path, std::uint32_t channels) {
    VKFACE_CHECK(channels == 1 || channels == 3);
    const cv::Mat m = cv::imread(path.string(), channels == 3 ? cv::IMREAD_COLOR : cv::IMREAD_GRAYSCALE);
    if (m.empty()) {
        return makeError(
            fmt::format("could not read the image {} (missing, or not an image OpenCV can decode)", path.string()));
    }
    cv::Mat rgb;
    if (channels == 3) {
        cv::cvtColor(m, rgb, cv::COLOR_BGR2RGB);
    } else {
        rgb = m;
    }
    Image out;
    out.width = static_cast<std::uint32_t>(rgb.cols);
    out.height = static_cast<std::uint32_t>(rgb.rows);
    out.channels = channels;
    out.pixels.resize(std::size_t(out.width) * out.height * channels);
    for (int y = 0; y < rgb.rows; ++y) {
        std::copy_n(rgb.ptr<std::uint8_t>(y), std::size_t(out.width) * channels,
                    out.pixels.begin() + std::ptrdiff_t(y) * out.width * channels);
    }
    return out;
}

struct VideoWriter::State {
    cv::VideoWriter writer;
};

VideoWriter::VideoWriter() = default;
VideoWriter::VideoWriter(VideoWriter&&) noexcept = default;
VideoWriter& VideoWriter::operator=(VideoWriter&&) noexcept = default;
VideoWriter::~VideoWriter() {
    // Not closed: the video is incomplete, so the target keeps what it held and the partial file goes.
    if (state_) {
        state_->writer.release();
        std::error_code ec;
        std::filesystem::remove(temporary_, ec);
    }
}

Result<VideoWriter> VideoWriter::open(const std::filesystem::path& path, std::uint32_t width, std::uint32_t height,
                                      double fps) {
    const std::string ext = lowerExtension(path);
    int fourcc = 0;
    if (ext == ".avi") {
        fourcc = cv::VideoWriter::fourcc('M', 'J', 'P', 'G');
    } else if (ext == ".mkv") {
        fourcc = cv::VideoWriter::fourcc('F', 'F', 'V', '1');
    } else if (ext == ".mp4") {
        fourcc = cv::VideoWriter::fourcc('m', 'p', '4', 'v');
    } else {
        return makeError(fmt::format("cannot tell the video format of {}: use .avi (Motion JPEG), .mkv (lossless "
                                     "FFV1) or .mp4",
                                     path.string()));
    }
    VideoWriter out;
    out.state_ = std::make_unique<State>();
    out.path_ = path;
    out.temporary_ = temporaryFileFor(path);
    out.width_ = width;
    out.height_ = height;
    bool opened = false;
    try {
        opened = out.state_->writer.open(out.temporary_.string(), cv::CAP_FFMPEG, fourcc, fps,
                                         cv::Size(static_cast<int>(width), static_cast<int>(height)), true);
    } catch (const std::exception&) { // cv::Exception, or std::bad_alloc from its allocations
        opened = false;
    }
    if (!opened) {
        return makeError(fmt::format("could not open the video file {} for writing (is the folder writable, and "
                                     "does OpenCV have its FFmpeg backend?)",
                                     path.string()));
    }
    return out;
}

Result<void> VideoWriter::write(const Image& frame) {
    VKFACE_CHECK(state_ != nullptr);
    if (frame.width != width_ || frame.height != height_) {
        return makeError(fmt::format("video {}: frame {} is {}×{}, but the video is {}×{}", path_.string(), frames_,
                                     frame.width, frame.height, width_, height_));
    }
    cv::Mat bgr = toBgr(frame);
    if (frame.channels == 1) {
        cv::cvtColor(bgr, bgr, cv::COLOR_GRAY2BGR);
    }
    state_->writer.write(bgr);
    ++frames_;
    return {};
}

Result<void> VideoWriter::close() {
    if (!state_) {
        return {};
    }
    state_->writer.release();
    state_.reset();
    std::error_code ec;
    const std::uintmax_t size = std::filesystem::file_size(temporary_, ec);
    Result<void> result;
    if (frames_ == 0) {
        result =
            makeError(fmt::format("no frames were written to the video {}; it was left as it was", path_.string()));
    } else if (ec || size == 0) {
        result = makeError(fmt::format("the video file {} is empty after {} frames (disk full?); it was left as it was",
                                       path_.string(), frames_));
    } else {
        std::filesystem::rename(temporary_, path_, ec);
        if (ec) {
            result = makeError(
                fmt::format("could not move the finished video into place as {}: {}", path_.string(), ec.message()));
        }
    }
    if (!result) {
        std::filesystem::remove(temporary_, ec);
    }
    return result;
}

} // namespace vkface::renderer
