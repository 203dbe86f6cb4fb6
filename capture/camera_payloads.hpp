// Camera payloads for tests and benchmarks: a test image and its encodings as cameras send them (YUYV,
// MJPEG, GREY), made with OpenCV's colour conversion and JPEG encoder, the inverses of what the camera code
// decodes with.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

namespace vkface::capture {

// A smooth RGB8 pattern that changes with `index`, tightly packed.
std::vector<std::uint8_t> testPattern(std::uint64_t index, std::uint32_t width, std::uint32_t height);
std::vector<std::uint8_t> encodeYuyv(std::span<const std::uint8_t> rgb, std::uint32_t width, std::uint32_t height);
std::vector<std::uint8_t> encodeMjpeg(std::span<const std::uint8_t> rgb, std::uint32_t width, std::uint32_t height,
                                      int quality = 90);
std::vector<std::uint8_t> encodeGrey(std::span<const std::uint8_t> rgb, std::uint32_t width, std::uint32_t height);
// A payload function for ScriptedCamera that sends testPattern(index) in whichever format was negotiated.
std::function<std::vector<std::uint8_t>(std::uint64_t, std::uint32_t, std::uint32_t, std::uint32_t)>
testPatternPayload();

} // namespace vkface::capture
