#include "core/check.hpp"

#include <cstdio>
#include <cstdlib>

namespace vkface {

void checkFailed(const char* expression, const char* file, int line, const char* message) {
    std::fprintf(stderr, "vkface: internal error at %s:%d: check failed: %s%s%s\n", file, line, expression,
                 message ? ": " : "", message ? message : "");
    std::fflush(stderr);
    std::abort();
}

} // namespace vkface
