// The video's side-by-side frame against a per-pixel reference: the avatar as it is, the camera scaled to its
// height (nearest pixel), for each capture format, on odd sizes and padded camera rows, and into storage that
// held a larger frame before.
#include "live/video_output.hpp"

#include <gtest/gtest.h>

namespace vkface::live {
namespace {

renderer::Image avatarImage(std::uint32_t w, std::uint32_t h, std::uint32_t channels) {
    renderer::Image a;
    a.width = w;
    a.height = h;
    a.channels = channels;
    a.pixels.resize(std::size_t(w) * h * channels);
    for (std::size_t i = 0; i < a.pixels.size(); ++i) {
        a.pixels[i] = std::uint8_t(i * 13 + 5);
    }
    return a;
}

capture::Frame cameraFrame(std::uint32_t w, std::uint32_t h, capture::PixelFormat format, std::uint32_t padding) {
    capture::Frame f;
    f.reshape(w, h, format);
    const std::uint32_t bpp = capture::bytesPerPixel(format);
    f.rowBytes = w * bpp + padding;
    f.pixels.assign(std::size_t(f.rowBytes) * h, 0);
    for (std::size_t i = 0; i < f.pixels.size(); ++i) {
        f.pixels[i] = std::uint8_t(i * 7 + 1);
    }
    return f;
}

// Pixel (x, y) of the expected frame, the plain way.
std::array<std::uint8_t, 3> expected(const renderer::Image& a, const capture::Frame& c, std::uint32_t camW,
                                     std::uint32_t x, std::uint32_t y) {
    if (x < a.width) {
        const std::uint32_t k = a.channels;
        return {a.at(x, y, 0), a.at(x, y, k == 1 ? 0 : 1), a.at(x, y, k == 1 ? 0 : 2)};
    }
    const std::uint32_t sx = std::min(c.width - 1, std::uint32_t(std::uint64_t(x - a.width) * c.width / camW));
    const std::uint32_t sy = std::min(c.height - 1, std::uint32_t(std::uint64_t(y) * c.height / a.height));
    const std::uint8_t* p =
        c.pixels.data() + std::size_t(sy) * c.rowBytes + std::size_t(sx) * capture::bytesPerPixel(c.format);
    switch (c.format) {
    case capture::PixelFormat::Gray8:
        return {p[0], p[0], p[0]};
    case capture::PixelFormat::Bgr8:
    case capture::PixelFormat::Bgra8:
        return {p[2], p[1], p[0]};
    default:
        return {p[0], p[1], p[2]};
    }
}

TEST(SideBySide, MatchesThePerPixelReference) {
    renderer::Image out = sideBySide(avatarImage(64, 48, 3), cameraFrame(80, 60, capture::PixelFormat::Rgb8, 0));
    for (capture::PixelFormat format :
         {capture::PixelFormat::Gray8, capture::PixelFormat::Rgb8, capture::PixelFormat::Rgba8,
          capture::PixelFormat::Bgr8, capture::PixelFormat::Bgra8}) {
        for (std::uint32_t channels : {1u, 3u}) {
            const renderer::Image a = avatarImage(13, 17, channels);
            const capture::Frame c = cameraFrame(29, 23, format, 3);
            sideBySide(a, c, out); // into the larger frame's storage
            const std::uint32_t camW = std::uint32_t(std::uint64_t(c.width) * a.height / c.height);
            ASSERT_EQ(out.width, a.width + camW);
            ASSERT_EQ(out.height, a.height);
            ASSERT_EQ(out.channels, 3u);
            ASSERT_EQ(out.pixels.size(), std::size_t(out.width) * out.height * 3);
            for (std::uint32_t y = 0; y < out.height; ++y) {
                for (std::uint32_t x = 0; x < out.width; ++x) {
                    const auto want = expected(a, c, camW, x, y);
                    for (std::uint32_t k = 0; k < 3; ++k) {
                        ASSERT_EQ(out.at(x, y, k), want[k])
                            << "format " << int(format) << ", avatar channels " << channels << ", pixel " << x << ","
                            << y << " channel " << k;
                    }
                }
            }
        }
    }
}

} // namespace
} // namespace vkface::live
