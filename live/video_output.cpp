#include "live/video_output.hpp"

#include <fmt/format.h>

#include <algorithm>

namespace vkface::live {

namespace {

// Where each of a camera row's pixels' red, green and blue bytes are, from the pixel's first byte.
struct ChannelOrder {
    std::uint32_t r, g, b;
};

ChannelOrder channelOrder(capture::PixelFormat format) {
    switch (format) {
    case capture::PixelFormat::Gray8:
        return {0, 0, 0};
    case capture::PixelFormat::Rgb8:
    case capture::PixelFormat::Rgba8:
        return {0, 1, 2};
    case capture::PixelFormat::Bgr8:
    case capture::PixelFormat::Bgra8:
        return {2, 1, 0};
    }
    return {0, 1, 2};
}

} // namespace

// On the video sink's thread, once per frame: 1280x480 bytes times three, so row by row, with the camera's
// source columns worked out once, and into storage kept from the frame before.
void sideBySide(const renderer::Image& avatar, const capture::Frame& camera, renderer::Image& out) {
    const std::uint32_t h = avatar.height;
    const std::uint32_t camW =
        camera.height == 0 ? 0
                           : std::max<std::uint32_t>(1, std::uint32_t(std::uint64_t(camera.width) * h / camera.height));
    out.width = avatar.width + camW;
    out.height = h;
    out.channels = 3;
    out.pixels.resize(std::size_t(out.width) * h * 3);
    const std::size_t bpp = capture::bytesPerPixel(camera.format);
    const ChannelOrder order = channelOrder(camera.format);
    std::vector<std::size_t> sourceColumn(camW);
    for (std::uint32_t x = 0; x < camW; ++x) {
        sourceColumn[x] = std::min(camera.width - 1, std::uint32_t(std::uint64_t(x) * camera.width / camW)) * bpp;
    }
    for (std::uint32_t y = 0; y < h; ++y) {
        std::uint8_t* row = out.pixels.data() + std::size_t(y) * out.width * 3;
        const std::uint8_t* a = avatar.pixels.data() + std::size_t(y) * avatar.width * avatar.channels;
        if (avatar.channels == 3) {
            std::copy_n(a, std::size_t(avatar.width) * 3, row);
        } else {
            for (std::uint32_t x = 0; x < avatar.width; ++x) {
                row[3 * x] = row[3 * x + 1] = row[3 * x + 2] = a[x];
            }
        }
        if (camW == 0) {
            continue;
        }
        const std::uint32_t sy = std::min(camera.height - 1, std::uint32_t(std::uint64_t(y) * camera.height / h));
        const std::uint8_t* c = camera.row(sy).data();
        std::uint8_t* dst = row + std::size_t(avatar.width) * 3;
        for (std::uint32_t x = 0; x < camW; ++x) {
            const std::uint8_t* p = c + sourceColumn[x];
            dst[3 * x] = p[order.r];
            dst[3 * x + 1] = p[order.g];
            dst[3 * x + 2] = p[order.b];
        }
    }
}

renderer::Image sideBySide(const renderer::Image& avatar, const capture::Frame& camera) {
    renderer::Image out;
    sideBySide(avatar, camera, out);
    return out;
}

Result<void> VideoOutput::write(const VideoFrame& frame) {
    const renderer::Image* image = &frame.avatar;
    if (frame.camera) {
        sideBySide(frame.avatar, *frame.camera, composed_);
        image = &composed_;
    }
    if (!writer_) {
        VKFACE_ASSIGN(renderer::VideoWriter w, renderer::VideoWriter::open(path_, image->width, image->height, fps_));
        writer_.emplace(std::move(w));
    }
    return writer_->write(*image);
}

Result<void> VideoOutput::close() {
    return writer_ ? writer_->close() : Result<void>();
}

} // namespace vkface::live
