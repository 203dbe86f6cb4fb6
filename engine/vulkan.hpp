// The one include for Vulkan in the project: volk's function pointers (loaded at run time, so a machine
// without a Vulkan loader gets an error message rather than a dynamic-linker failure), the names of VkResult
// codes, and the conversion of a failed call into an Error a user can act on.
#pragma once

#include "core/result.hpp"

#include <volk.h>

#include <string>
#include <string_view>

namespace vkface {

const char* vkResultName(VkResult result);

// "what failed: VK_ERROR_... (advice)". The advice names what a user can do for the codes that have
// causes outside the program: out of memory, a lost device, a missing driver or feature.
Error vkError(VkResult result, std::string_view what);

[[noreturn]] void vkCheckFailed(VkResult result, const char* expression, const char* file, int line);

} // namespace vkface

// For calls whose failure means a bug in vkface (a wrong argument), not an outside cause. Aborts in every build.
#define VK_CHECK(call)                                                                                                 \
    do {                                                                                                               \
        VkResult vkfaceCheckResult = (call);                                                                           \
        if (vkfaceCheckResult != VK_SUCCESS) {                                                                         \
            ::vkface::vkCheckFailed(vkfaceCheckResult, #call, __FILE__, __LINE__);                                     \
        }                                                                                                              \
    } while (false)

// Returns vkError(result, what) from the enclosing function when the call fails.
#define VK_TRY(call, what)                                                                                             \
    do {                                                                                                               \
        VkResult vkfaceTryResult = (call);                                                                             \
        if (vkfaceTryResult != VK_SUCCESS) {                                                                           \
            return ::vkface::vkError(vkfaceTryResult, what);                                                           \
        }                                                                                                              \
    } while (false)
