#include "capture/pixel_convert.hpp"

#include "capture/v4l2_device.hpp"

#include <exception>
#include <fmt/format.h>
#include <linux/videodev2.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace vkface::capture {

namespace {

int cvType(PixelFormat format) {
    return CV_8UC(static_cast<int>(bytesPerPixel(format)));
}

// cv::cvtColor codes from a 3-channel source in RGB (or BGR) order to each output; -1 means a plain copy.
int fromRgb(PixelFormat output, bool sourceIsBgr) {
    switch (output) {
    case PixelFormat::Gray8:
        return sourceIsBgr ? cv::COLOR_BGR2GRAY : cv::COLOR_RGB2GRAY;
    case PixelFormat::Rgb8:
        return sourceIsBgr ? cv::COLOR_BGR2RGB : -1;
    case PixelFormat::Bgr8:
        return sourceIsBgr ? -1 : cv::COLOR_RGB2BGR;
    case PixelFormat::Rgba8:
        return sourceIsBgr ? cv::COLOR_BGR2RGBA : cv::COLOR_RGB2RGBA;
    case PixelFormat::Bgra8:
        return sourceIsBgr ? cv::COLOR_BGR2BGRA : cv::COLOR_RGB2BGRA;
    }
    return -1;
}

int fromGray(PixelFormat output) {
    switch (output) {
    case PixelFormat::Gray8:
        return -1;
    case PixelFormat::Rgb8:
    case PixelFormat::Bgr8:
        return cv::COLOR_GRAY2RGB;
    case PixelFormat::Rgba8:
    case PixelFormat::Bgra8:
        return cv::COLOR_GRAY2RGBA;
    }
    return -1;
}

int fromYuv422(PixelFormat output, bool uyvy) {
    switch (output) {
    case PixelFormat::Gray8:
        return uyvy ? cv::COLOR_YUV2GRAY_UYVY : cv::COLOR_YUV2GRAY_YUYV;
    case PixelFormat::Rgb8:
        return uyvy ? cv::COLOR_YUV2RGB_UYVY : cv::COLOR_YUV2RGB_YUYV;
    case PixelFormat::Bgr8:
        return uyvy ? cv::COLOR_YUV2BGR_UYVY : cv::COLOR_YUV2BGR_YUYV;
    case PixelFormat::Rgba8:
        return uyvy ? cv::COLOR_YUV2RGBA_UYVY : cv::COLOR_YUV2RGBA_YUYV;
    case PixelFormat::Bgra8:
        return uyvy ? cv::COLOR_YUV2BGRA_UYVY : cv::COLOR_YUV2BGRA_YUYV;
    }
    return -1;
}

void convertInto(const cv::Mat& source, int code, cv::Mat& destination) {
    if (code < 0) {
        source.copyTo(destination);
    } else {
        cv::cvtColor(source, destination, code);
    }
}

} // namespace

Result<void> convertPayload(const CameraPayload& payload, PixelFormat output, Frame& out) {
    VKFACE_CHECK(payload.width > 0 && payload.height > 0);
    const int w = static_cast<int>(payload.width);
    const int h = static_cast<int>(payload.height);
    const std::string name = fourccName(payload.fourcc);
    out.reshape(payload.width, payload.height, output);
    cv::Mat destination(h, w, cvType(output), out.pixels.data(), out.rowBytes);
    void* bytes = const_cast<std::uint8_t*>(payload.bytes.data());

    if (payload.fourcc == V4L2_PIX_FMT_MJPEG || payload.fourcc == V4L2_PIX_FMT_JPEG) {
        if (payload.bytes.empty()) {
            return makeError(fmt::format("empty {} frame", name));
        }
        const cv::Mat encoded(1, static_cast<int>(payload.bytes.size()), CV_8UC1, bytes);
        const bool gray = output == PixelFormat::Gray8;
        // A fresh image each time: on failure cv::imdecode leaves an output image it was given untouched (or
        // half written), which would pass a corrupt frame off as the previous one.
        cv::Mat decoded;
        try {
            decoded =
                cv::imdecode(encoded, (gray ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR) | cv::IMREAD_IGNORE_ORIENTATION);
        } catch (const std::exception& e) { // cv::Exception, or std::bad_alloc from its allocations
            return makeError(fmt::format("corrupt {} frame: {}", name, e.what()));
        }
        if (decoded.empty()) {
            return makeError(
                fmt::format("corrupt {} frame of {} bytes: it does not decode", name, payload.bytes.size()));
        }
        if (decoded.cols != w || decoded.rows != h) {
            return makeError(fmt::format("{} frame decodes to {}x{}, not the negotiated {}x{}", name, decoded.cols,
                                         decoded.rows, w, h));
        }
        convertInto(decoded, gray ? -1 : fromRgb(output, /*sourceIsBgr=*/true), destination);
        return {};
    }

    int channels = 0;
    int code = -1;
    switch (payload.fourcc) {
    case V4L2_PIX_FMT_GREY:
        channels = 1;
        code = fromGray(output);
        break;
    case V4L2_PIX_FMT_YUYV:
    case V4L2_PIX_FMT_UYVY:
        channels = 2;
        code = fromYuv422(output, payload.fourcc == V4L2_PIX_FMT_UYVY);
        break;
    case V4L2_PIX_FMT_RGB24:
    case V4L2_PIX_FMT_BGR24:
        channels = 3;
        code = fromRgb(output, payload.fourcc == V4L2_PIX_FMT_BGR24);
        break;
    default:
        return makeError(fmt::format("camera format {} is not one vkface decodes", name));
    }
    const std::size_t packedRow = static_cast<std::size_t>(w) * channels;
    const std::size_t stride = payload.bytesPerLine == 0 ? packedRow : payload.bytesPerLine;
    const std::size_t needed = stride * (payload.height - 1) + packedRow;
    if (stride < packedRow || payload.bytes.size() < needed) {
        return makeError(fmt::format("{} frame of {} bytes is short of the {} bytes of a {}x{} image", name,
                                     payload.bytes.size(), needed, w, h));
    }
    const cv::Mat source(h, w, CV_8UC(channels), bytes, stride);
    convertInto(source, code, destination);
    return {};
}

} // namespace vkface::capture
