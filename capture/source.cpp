#include "capture/source.hpp"

namespace vkface::capture {

namespace {

struct FormatName {
    PixelFormat format;
    const char* name;
    std::uint32_t bytes;
};

constexpr FormatName kFormats[] = {
    {PixelFormat::Gray8, "gray8", 1}, {PixelFormat::Rgb8, "rgb8", 3},   {PixelFormat::Bgr8, "bgr8", 3},
    {PixelFormat::Rgba8, "rgba8", 4}, {PixelFormat::Bgra8, "bgra8", 4},
};

const FormatName& entry(PixelFormat format) {
    for (const FormatName& f : kFormats) {
        if (f.format == format) {
            return f;
        }
    }
    VKFACE_CHECK_MSG(false, "unknown PixelFormat value");
    return kFormats[0];
}

} // namespace

std::uint32_t bytesPerPixel(PixelFormat format) {
    return entry(format).bytes;
}
const char* pixelFormatName(PixelFormat format) {
    return entry(format).name;
}

std::optional<PixelFormat> parsePixelFormat(std::string_view name) {
    for (const FormatName& f : kFormats) {
        if (name == f.name) {
            return f.format;
        }
    }
    return std::nullopt;
}

void Frame::reshape(std::uint32_t newWidth, std::uint32_t newHeight, PixelFormat newFormat) {
    width = newWidth;
    height = newHeight;
    format = newFormat;
    rowBytes = newWidth * bytesPerPixel(newFormat);
    pixels.resize(static_cast<std::size_t>(rowBytes) * newHeight);
}

std::span<const std::uint8_t> Frame::row(std::uint32_t y) const {
    VKFACE_CHECK(y < height && pixels.size() >= static_cast<std::size_t>(rowBytes) * height);
    return {pixels.data() + static_cast<std::size_t>(y) * rowBytes, width * bytesPerPixel(format)};
}

std::span<std::uint8_t> Frame::row(std::uint32_t y) {
    VKFACE_CHECK(y < height && pixels.size() >= static_cast<std::size_t>(rowBytes) * height);
    return {pixels.data() + static_cast<std::size_t>(y) * rowBytes, width * bytesPerPixel(format)};
}

const char* sourceEventName(SourceEvent event) {
    switch (event) {
    case SourceEvent::Frame:
        return "frame";
    case SourceEvent::Gap:
        return "gap";
    case SourceEvent::Idle:
        return "idle";
    case SourceEvent::End:
        return "end";
    }
    return "?";
}

} // namespace vkface::capture
