#include "tests/support/temp_dir.hpp"

#include "core/check.hpp"

#include <csignal>
#include <cstdlib>
#include <string>
#include <sys/resource.h>

namespace vkface::testing {

TempDir::TempDir(std::string_view prefix) {
    std::string pattern = (std::filesystem::temp_directory_path() / (std::string(prefix) + "-XXXXXX")).string();
    VKFACE_CHECK(mkdtemp(pattern.data()) != nullptr);
    path_ = pattern;
}

TempDir::~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
}

void withFileSizeLimit(std::size_t bytes, const std::function<void()>& body) {
    rlimit old{};
    VKFACE_CHECK(getrlimit(RLIMIT_FSIZE, &old) == 0);
    rlimit limit = old;
    limit.rlim_cur = bytes;
    const auto previous = std::signal(SIGXFSZ, SIG_IGN);
    VKFACE_CHECK(setrlimit(RLIMIT_FSIZE, &limit) == 0);
    body();
    setrlimit(RLIMIT_FSIZE, &old);
    std::signal(SIGXFSZ, previous);
}

} // namespace vkface::testing
