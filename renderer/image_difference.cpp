// compareImages (image_io.hpp) on its own, without OpenCV: what render-bench needs of image_io, for the GPU
// bundle's build that leaves OpenCV out (cmake/Bundle.cmake).
#include "core/check.hpp"
#include "renderer/image_io.hpp"

#include <algorithm>
#include <cstdlib>

namespace vkface::renderer {

ImageDifference compareImages(const Image& a, const Image& b, std::uint32_t threshold) {
    VKFACE_CHECK(a.width == b.width && a.height == b.height && a.channels == b.channels);
    ImageDifference d;
    std::uint64_t sum = 0;
    std::uint64_t over = 0;
    for (std::size_t i = 0; i < a.pixels.size(); ++i) {
        const std::uint32_t diff = static_cast<std::uint32_t>(std::abs(int(a.pixels[i]) - int(b.pixels[i])));
        sum += diff;
        d.maxAbs = std::max(d.maxAbs, diff);
        over += diff > threshold ? 1 : 0;
    }
    if (!a.pixels.empty()) {
        d.meanAbs = double(sum) / double(a.pixels.size());
        d.fractionOver = double(over) / double(a.pixels.size());
    }
    return d;
}

} // namespace vkface::renderer
