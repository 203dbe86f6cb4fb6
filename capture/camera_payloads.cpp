#include "capture/camera_payloads.hpp"

#include "core/check.hpp"

#include <cmath>
#include <linux/videodev2.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <utility>

namespace vkface::capture {

std::vector<std::uint8_t> testPattern(std::uint64_t index, std::uint32_t width, std::uint32_t height) {
    std::vector<std::uint8_t> rgb(static_cast<std::size_t>(width) * height * 3);
    const double phase = static_cast<double>(index % 1000) * 0.37;
    for (std::uint32_t y = 0; y < height; ++y) {
        for (std::uint32_t x = 0; x < width; ++x) {
            std::uint8_t* p = &rgb[(static_cast<std::size_t>(y) * width + x) * 3];
            const double u = static_cast<double>(x) / width;
            const double v = static_cast<double>(y) / height;
            p[0] = static_cast<std::uint8_t>(127.5 + 100 * std::sin(6.0 * u + phase));
            p[1] = static_cast<std::uint8_t>(127.5 + 100 * std::cos(5.0 * v - phase));
            p[2] = static_cast<std::uint8_t>(127.5 + 100 * std::sin(4.0 * (u + v) + 2 * phase));
        }
    }
    return rgb;
}

std::vector<std::uint8_t> encodeYuyv(std::span<const std::uint8_t> rgb, std::uint32_t width, std::uint32_t height) {
    VKFACE_CHECK(width % 2 == 0 && height % 2 == 0 && rgb.size() == static_cast<std::size_t>(width) * height * 3);
    const int w = static_cast<int>(width);
    const int h = static_cast<int>(height);
    const cv::Mat image(h, w, CV_8UC3, const_cast<std::uint8_t*>(rgb.data()));
    cv::Mat i420;
    cv::cvtColor(image, i420, cv::COLOR_RGB2YUV_I420); // BT.601, as cv::COLOR_YUV2RGB_YUYV reads it back
    const std::uint8_t* yPlane = i420.ptr<std::uint8_t>(0);
    const std::uint8_t* uPlane = yPlane + static_cast<std::size_t>(w) * h;
    const std::uint8_t* vPlane = uPlane + static_cast<std::size_t>(w / 2) * (h / 2);
    std::vector<std::uint8_t> yuyv(static_cast<std::size_t>(w) * h * 2);
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; x += 2) {
            std::uint8_t* out = &yuyv[(static_cast<std::size_t>(y) * w + x) * 2];
            const std::size_t c = static_cast<std::size_t>(y / 2) * (w / 2) + x / 2;
            out[0] = yPlane[static_cast<std::size_t>(y) * w + x];
            out[1] = uPlane[c];
            out[2] = yPlane[static_cast<std::size_t>(y) * w + x + 1];
            out[3] = vPlane[c];
        }
    }
    return yuyv;
}

std::vector<std::uint8_t> encodeMjpeg(std::span<const std::uint8_t> rgb, std::uint32_t width, std::uint32_t height,
                                      int quality) {
    VKFACE_CHECK(rgb.size() == static_cast<std::size_t>(width) * height * 3);
    const cv::Mat image(static_cast<int>(height), static_cast<int>(width), CV_8UC3,
                        const_cast<std::uint8_t*>(rgb.data()));
    cv::Mat bgr;
    cv::cvtColor(image, bgr, cv::COLOR_RGB2BGR);
    std::vector<std::uint8_t> jpeg;
    cv::imencode(".jpg", bgr, jpeg, {cv::IMWRITE_JPEG_QUALITY, quality});
    return jpeg;
}

std::vector<std::uint8_t> encodeGrey(std::span<const std::uint8_t> rgb, std::uint32_t width, std::uint32_t height) {
    VKFACE_CHECK(rgb.size() == static_cast<std::size_t>(width) * height * 3);
    const cv::Mat image(static_cast<int>(height), static_cast<int>(width), CV_8UC3,
                        const_cast<std::uint8_t*>(rgb.data()));
    cv::Mat gray;
    cv::cvtColor(image, gray, cv::COLOR_RGB2GRAY);
    return {gray.data, gray.data + gray.total()};
}

std::function<std::vector<std::uint8_t>(std::uint64_t, std::uint32_t, std::uint32_t, std::uint32_t)>
testPatternPayload() {
    return [](std::uint64_t index, std::uint32_t fourcc, std::uint32_t width, std::uint32_t height) {
        std::vector<std::uint8_t> rgb = testPattern(index, width, height);
        switch (fourcc) {
        case V4L2_PIX_FMT_YUYV:
            return encodeYuyv(rgb, width, height);
        case V4L2_PIX_FMT_MJPEG:
        case V4L2_PIX_FMT_JPEG:
            return encodeMjpeg(rgb, width, height);
        case V4L2_PIX_FMT_GREY:
            return encodeGrey(rgb, width, height);
        case V4L2_PIX_FMT_BGR24:
            for (std::size_t i = 0; i + 2 < rgb.size(); i += 3) {
                std::swap(rgb[i], rgb[i + 2]);
            }
            return rgb;
        default:
            return rgb;
        }
    };
}

} // namespace vkface::capture
