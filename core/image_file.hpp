// Writing an image file whole or not at all, for the modules that hand OpenCV their pictures (the renderer's
// PNGs, exported camera frames, the alignment plot): cv::imwrite into a temporary file beside the target,
// renamed over it (files.hpp replaceFileWith). Its own library, vkface_core_image, so that vkface_core needs
// no OpenCV.
#pragma once

#include "core/result.hpp"

#include <filesystem>

namespace cv {
class Mat;
}

namespace vkface {

// `image` in OpenCV's channel order (BGR, BGRA or gray), in the format the extension of `path` names. On any
// failure the previous file stays as it was and the error names the path and, where OpenCV gave one, its reason.
Result<void> writeImageFile(const std::filesystem::path& path, const cv::Mat& image);

} // namespace vkface
