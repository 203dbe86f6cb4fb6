#include "tests/fuzz/targets.hpp"

#include "core/result.hpp"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <string>
#include <unistd.h>

namespace vkface::fuzz {

const std::filesystem::path& scratchFolder() {
    static const std::filesystem::path folder = [] {
        std::filesystem::path p =
            std::filesystem::temp_directory_path() / ("vkface-fuzz-" + std::to_string(::getpid()));
        std::filesystem::create_directories(p);
        return p;
    }();
    return folder;
}

void writeFile(const std::filesystem::path& path, Bytes data) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data.data()), static_cast<std::streamsize>(data.size()));
    VKFACE_CHECK_MSG(out.good(), "the fuzz scratch file must be writable");
}

} // namespace vkface::fuzz
