// Conversion of camera payloads (V4L2 formats) into the engine's input formats, with OpenCV doing the
// decoding and colour conversion (cv::imdecode for MJPEG, cv::cvtColor for YUV).
#pragma once

#include "capture/source.hpp"

#include <cstdint>
#include <span>

namespace vkface::capture {

struct CameraPayload {
    std::uint32_t fourcc = 0; // a V4L2 pixel format (isDecodable)
    std::uint32_t width = 0;
    std::uint32_t height = 0;
    std::uint32_t bytesPerLine = 0; // of uncompressed formats; 0 means tightly packed
    std::span<const std::uint8_t> bytes;
};

// Converts `payload` into `out` (reshaped to the payload's size and `output`, tightly packed, its storage
// reused); the frame's other fields are left as they are. Fails for a payload that is too short for its
// size, or a compressed frame that does not decode to the expected size (a corrupt frame): the caller
// drops it.
Result<void> convertPayload(const CameraPayload& payload, PixelFormat output, Frame& out);

} // namespace vkface::capture
