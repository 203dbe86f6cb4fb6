#include "capture/frame_image.hpp"

#include "core/image_file.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace vkface::capture {

Result<void> writeFrameImage(const std::filesystem::path& path, const Frame& frame) {
    VKFACE_CHECK(frame.width > 0 && frame.height > 0);
    const int channels = static_cast<int>(bytesPerPixel(frame.format));
    const cv::Mat image(static_cast<int>(frame.height), static_cast<int>(frame.width), CV_8UC(channels),
                        const_cast<std::uint8_t*>(frame.pixels.data()), frame.rowBytes);
    // OpenCV writes blue-first images.
    cv::Mat ordered;
    switch (frame.format) {
    case PixelFormat::Rgb8:
        cv::cvtColor(image, ordered, cv::COLOR_RGB2BGR);
        break;
    case PixelFormat::Rgba8:
        cv::cvtColor(image, ordered, cv::COLOR_RGBA2BGRA);
        break;
    default:
        ordered = image;
    }
    return writeImageFile(path, ordered);
}

} // namespace vkface::capture
