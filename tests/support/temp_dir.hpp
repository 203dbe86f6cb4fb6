// A fresh folder under the system's temporary directory, removed with everything in it on destruction.
#pragma once

#include <filesystem>
#include <string_view>

namespace vkface::testing {

class TempDir {
public:
    explicit TempDir(std::string_view prefix = "vkface");
    ~TempDir();
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;

    const std::filesystem::path& path() const { return path_; }
    std::filesystem::path operator/(const std::filesystem::path& name) const { return path_ / name; }

private:
    std::filesystem::path path_;
};

} // namespace vkface::testing
