// A fresh folder under the system's temporary directory, removed with everything in it on destruction; and
// a file size limit for tests of writes that fail halfway.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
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

// Runs `body` with this process's files limited to `bytes` (RLIMIT_FSIZE): a write past it fails with EFBIG
// ("File too large"), as a full disk fails with ENOSPC, instead of raising SIGXFSZ. Both are restored after.
void withFileSizeLimit(std::size_t bytes, const std::function<void()>& body);

} // namespace vkface::testing
