#include "live/device_fallback.hpp"

#include <fmt/format.h>

#include <cstdlib>

namespace vkface::live {

bool isLavapipe(const DeviceContext& device) {
    return device.driverId() == VK_DRIVER_ID_MESA_LLVMPIPE;
}

bool isDeviceLost(const Error& error) {
    return error.vkResult == VK_ERROR_DEVICE_LOST;
}

Result<OpenedDevice> openDeviceWithFallback(const DeviceOptions& options) {
    Result<std::unique_ptr<DeviceContext>> first = DeviceContext::create(options);
    if (first) {
        return OpenedDevice{std::move(first).value(), std::nullopt};
    }
    std::string asked = options.deviceSelector;
    if (asked.empty()) {
        const char* env = std::getenv("VKFACE_DEVICE");
        asked = env && *env ? fmt::format("{} (VKFACE_DEVICE)", env) : std::string("the best device");
    }
    if (asked == kLavapipeSelector) {
        return first.error();
    }
    DeviceOptions cpu = options;
    cpu.deviceSelector = kLavapipeSelector;
    Result<std::unique_ptr<DeviceContext>> second = DeviceContext::create(cpu);
    if (!second) {
        return makeError(fmt::format("the Vulkan device {} cannot be used ({}), and neither can lavapipe ({}); "
                                     "install Mesa's Vulkan drivers (Debian: mesa-vulkan-drivers)",
                                     asked, first.error().message, second.error().message));
    }
    return OpenedDevice{std::move(second).value(),
                        fmt::format("the Vulkan device {} cannot be used ({}); falling back to lavapipe, "
                                    "Mesa's CPU driver",
                                    asked, first.error().message)};
}

} // namespace vkface::live
