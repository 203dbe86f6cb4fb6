#include "core/image_file.hpp"

#include "core/files.hpp"

#include <exception>
#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace vkface {

Result<void> writeImageFile(const std::filesystem::path& path, const cv::Mat& image) {
    return replaceFileWith(path, [&](const std::filesystem::path& partial) -> Result<void> {
        bool written = false;
        std::string reason;
        try {
            written = cv::imwrite(partial.string(), image);
        } catch (const std::exception& e) { // cv::Exception, or std::bad_alloc from its allocations
            reason = e.what();
        }
        if (!written) {
            return makeError(fmt::format("could not write the image {}{}{} (is the folder there and writable, the "
                                         "disk not full, and the extension an image format?)",
                                         path.string(), reason.empty() ? "" : ": ", reason));
        }
        return {};
    });
}

} // namespace vkface
