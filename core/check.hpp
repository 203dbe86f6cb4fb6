// Invariant checks that abort with file, line and expression in every build type (they do not vanish with
// NDEBUG). For failures with causes outside the program, return a Result instead (result.hpp).
#pragma once

namespace vkface {
[[noreturn]] void checkFailed(const char* expression, const char* file, int line, const char* message);
} // namespace vkface

#define VKFACE_CHECK(expr) ((expr) ? static_cast<void>(0) : ::vkface::checkFailed(#expr, __FILE__, __LINE__, nullptr))
#define VKFACE_CHECK_MSG(expr, msg)                                                                                    \
    ((expr) ? static_cast<void>(0) : ::vkface::checkFailed(#expr, __FILE__, __LINE__, (msg)))
