#include "tools/lib/shared_data.hpp"

namespace vkface::tools {

std::filesystem::path sharedData(std::string_view relative) {
    return (std::filesystem::path(VKFACE_SOURCE_DIR) / ".." / "shared" / relative).lexically_normal();
}

} // namespace vkface::tools
