// A frame as an image file (PNG, lossless; or any format OpenCV writes, by extension), for looking at
// recordings and exporting training images.
#pragma once

#include "capture/source.hpp"

#include <filesystem>

namespace vkface::capture {

Result<void> writeFrameImage(const std::filesystem::path& path, const Frame& frame);

} // namespace vkface::capture
