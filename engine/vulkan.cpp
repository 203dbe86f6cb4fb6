#include "engine/vulkan.hpp"

#include <cstdio>
#include <cstdlib>

namespace vkface {

const char* vkResultName(VkResult result) {
    switch (result) {
#define VKFACE_RESULT_CASE(name)                                                                                       \
    case name:                                                                                                         \
        return #name;
        VKFACE_RESULT_CASE(VK_SUCCESS)
        VKFACE_RESULT_CASE(VK_NOT_READY)
        VKFACE_RESULT_CASE(VK_TIMEOUT)
        VKFACE_RESULT_CASE(VK_EVENT_SET)
        VKFACE_RESULT_CASE(VK_EVENT_RESET)
        VKFACE_RESULT_CASE(VK_INCOMPLETE)
        VKFACE_RESULT_CASE(VK_ERROR_OUT_OF_HOST_MEMORY)
        VKFACE_RESULT_CASE(VK_ERROR_OUT_OF_DEVICE_MEMORY)
        VKFACE_RESULT_CASE(VK_ERROR_INITIALIZATION_FAILED)
        VKFACE_RESULT_CASE(VK_ERROR_DEVICE_LOST)
        VKFACE_RESULT_CASE(VK_ERROR_MEMORY_MAP_FAILED)
        VKFACE_RESULT_CASE(VK_ERROR_LAYER_NOT_PRESENT)
        VKFACE_RESULT_CASE(VK_ERROR_EXTENSION_NOT_PRESENT)
        VKFACE_RESULT_CASE(VK_ERROR_FEATURE_NOT_PRESENT)
        VKFACE_RESULT_CASE(VK_ERROR_INCOMPATIBLE_DRIVER)
        VKFACE_RESULT_CASE(VK_ERROR_TOO_MANY_OBJECTS)
        VKFACE_RESULT_CASE(VK_ERROR_FORMAT_NOT_SUPPORTED)
        VKFACE_RESULT_CASE(VK_ERROR_FRAGMENTED_POOL)
        VKFACE_RESULT_CASE(VK_ERROR_UNKNOWN)
        VKFACE_RESULT_CASE(VK_ERROR_OUT_OF_POOL_MEMORY)
        VKFACE_RESULT_CASE(VK_ERROR_INVALID_EXTERNAL_HANDLE)
        VKFACE_RESULT_CASE(VK_ERROR_FRAGMENTATION)
        VKFACE_RESULT_CASE(VK_ERROR_INVALID_OPAQUE_CAPTURE_ADDRESS)
        VKFACE_RESULT_CASE(VK_PIPELINE_COMPILE_REQUIRED)
        VKFACE_RESULT_CASE(VK_ERROR_SURFACE_LOST_KHR)
        VKFACE_RESULT_CASE(VK_ERROR_NATIVE_WINDOW_IN_USE_KHR)
        VKFACE_RESULT_CASE(VK_SUBOPTIMAL_KHR)
        VKFACE_RESULT_CASE(VK_ERROR_OUT_OF_DATE_KHR)
        VKFACE_RESULT_CASE(VK_ERROR_VALIDATION_FAILED_EXT)
        VKFACE_RESULT_CASE(VK_ERROR_INVALID_SHADER_NV)
#undef VKFACE_RESULT_CASE
    default:
        return "VK_ERROR_(unrecognised)";
    }
}

namespace {

const char* adviceFor(VkResult result) {
    switch (result) {
    case VK_ERROR_OUT_OF_DEVICE_MEMORY:
        return "the device has run out of memory; close other programs using the GPU, use a smaller network "
               "configuration or --precision fp16, or pick another device with --device";
    case VK_ERROR_OUT_OF_HOST_MEMORY:
        return "the system has run out of memory; close other programs or use a smaller network configuration";
    case VK_ERROR_DEVICE_LOST:
        return "the Vulkan device was lost (a driver reset, a GPU hang or a crash in the driver); restart vkface, "
               "and if it happens again update the GPU driver or pick another device with --device";
    case VK_ERROR_INCOMPATIBLE_DRIVER:
        return "no installed Vulkan driver supports Vulkan 1.2; install mesa-vulkan-drivers, or a GPU driver";
    case VK_ERROR_INITIALIZATION_FAILED:
        return "the Vulkan driver failed to initialise; check that a Vulkan driver is installed "
               "(mesa-vulkan-drivers, or a GPU driver) and that this user may open the GPU";
    case VK_ERROR_LAYER_NOT_PRESENT:
        return "the Khronos validation layer is not installed; install vulkan-validationlayers, or run without "
               "validation";
    case VK_ERROR_EXTENSION_NOT_PRESENT:
    case VK_ERROR_FEATURE_NOT_PRESENT:
        return "the device lacks a capability vkface needs; pick another device with --device";
    default:
        return nullptr;
    }
}

} // namespace

Error vkError(VkResult result, std::string_view what) {
    std::string message = std::string(what) + " failed: " + vkResultName(result);
    if (const char* advice = adviceFor(result)) {
        message += " (";
        message += advice;
        message += ")";
    }
    return Error{std::move(message), static_cast<std::int32_t>(result)};
}

void vkCheckFailed(VkResult result, const char* expression, const char* file, int line) {
    std::fprintf(stderr, "vkface: internal error at %s:%d: %s returned %s\n", file, line, expression,
                 vkResultName(result));
    std::fflush(stderr);
    std::abort();
}

} // namespace vkface
