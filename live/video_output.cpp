#include "live/video_output.hpp"

#include <fmt/format.h>

#include <algorithm>

namespace vkface::live {

namespace {

// The RGB of pixel (x, y) of a capture frame.
void rgbAt(const capture::Frame& f, std::uint32_t x, std::uint32_t y, std::uint8_t* out) {
    const std::uint8_t* p = f.row(y).data() + std::size_t(x) * capture::bytesPerPixel(f.format);
    switch (f.format) {
    case capture::PixelFormat::Gray8:
        out[0] = out[1] = out[2] = p[0];
        return;
    case capture::PixelFormat::Rgb8:
    case capture::PixelFormat::Rgba8:
        out[0] = p[0], out[1] = p[1], out[2] = p[2];
        return;
    case capture::PixelFormat::Bgr8:
    case capture::PixelFormat::Bgra8:
        out[0] = p[2], out[1] = p[1], out[2] = p[0];
        return;
    }
}

} // namespace

renderer::Image sideBySide(const renderer::Image& avatar, const capture::Frame& camera) {
    const std::uint32_t h = avatar.height;
    const std::uint32_t camW =
        camera.height == 0 ? 0
                           : std::max<std::uint32_t>(1, std::uint32_t(std::uint64_t(camera.width) * h / camera.height));
    renderer::Image out;
    out.width = avatar.width + camW;
    out.height = h;
    out.channels = 3;
    out.pixels.assign(std::size_t(out.width) * h * 3, 0);
    for (std::uint32_t y = 0; y < h; ++y) {
        std::uint8_t* row = out.pixels.data() + std::size_t(y) * out.width * 3;
        for (std::uint32_t x = 0; x < avatar.width; ++x) {
            for (std::uint32_t c = 0; c < 3; ++c) {
                row[x * 3 + c] = avatar.at(x, y, avatar.channels == 1 ? 0 : c);
            }
        }
        if (camW == 0) {
            continue;
        }
        const std::uint32_t sy = std::min(camera.height - 1, std::uint32_t(std::uint64_t(y) * camera.height / h));
        for (std::uint32_t x = 0; x < camW; ++x) {
            const std::uint32_t sx = std::min(camera.width - 1, std::uint32_t(std::uint64_t(x) * camera.width / camW));
            rgbAt(camera, sx, sy, row + std::size_t(avatar.width + x) * 3);
        }
    }
    return out;
}

Result<void> VideoOutput::write(const VideoFrame& frame) {
    renderer::Image composed;
    const renderer::Image* image = &frame.avatar;
    if (frame.camera) {
        composed = sideBySide(frame.avatar, *frame.camera);
        image = &composed;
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
