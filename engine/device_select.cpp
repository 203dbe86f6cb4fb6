#include "engine/device_select.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <fmt/format.h>

namespace vkface {

namespace {

int typeRank(VkPhysicalDeviceType type) {
    switch (type) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU:
        return 0;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU:
        return 1;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU:
        return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU:
        return 3;
    default:
        return 4;
    }
}

std::string lower(std::string_view s) {
    std::string out(s);
    std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return std::tolower(c); });
    return out;
}

Result<void> usable(const PhysicalDeviceInfo& device, std::uint32_t minApiVersion) {
    if (device.apiVersion < minApiVersion) {
        return makeError(fmt::format("device '{}' supports Vulkan {}.{}, but vkface needs {}.{}; update its driver",
                                     device.name, VK_API_VERSION_MAJOR(device.apiVersion),
                                     VK_API_VERSION_MINOR(device.apiVersion), VK_API_VERSION_MAJOR(minApiVersion),
                                     VK_API_VERSION_MINOR(minApiVersion)),
                         VK_ERROR_INCOMPATIBLE_DRIVER);
    }
    if (!device.hasGraphicsComputeQueue) {
        return makeError(fmt::format("device '{}' has no queue that runs both graphics and compute", device.name),
                         VK_ERROR_FEATURE_NOT_PRESENT);
    }
    return {};
}

} // namespace

const char* physicalDeviceTypeName(VkPhysicalDeviceType type) {
    switch (type) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU:
        return "discrete GPU";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU:
        return "integrated GPU";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU:
        return "virtual GPU";
    case VK_PHYSICAL_DEVICE_TYPE_CPU:
        return "CPU";
    default:
        return "other";
    }
}

std::string describeDevices(std::span<const PhysicalDeviceInfo> devices) {
    std::string out;
    for (std::size_t i = 0; i < devices.size(); ++i) {
        const PhysicalDeviceInfo& d = devices[i];
        out += fmt::format("  {}: {} [{}, Vulkan {}.{}]\n", i, d.name, physicalDeviceTypeName(d.type),
                           VK_API_VERSION_MAJOR(d.apiVersion), VK_API_VERSION_MINOR(d.apiVersion));
    }
    return out;
}

Result<std::size_t> selectPhysicalDevice(std::span<const PhysicalDeviceInfo> devices, std::string_view selector,
                                         std::uint32_t minApiVersion) {
    if (devices.empty()) {
        return makeError("no Vulkan device found; install mesa-vulkan-drivers, or a GPU driver",
                         VK_ERROR_INITIALIZATION_FAILED);
    }
    if (!selector.empty()) {
        std::size_t index = 0;
        const char* end = selector.data() + selector.size();
        auto [ptr, ec] = std::from_chars(selector.data(), end, index);
        const bool isIndex = ec == std::errc() && ptr == end;
        std::vector<std::size_t> matches;
        if (isIndex) {
            if (index >= devices.size()) {
                return makeError(
                    fmt::format("there is no Vulkan device {}; the devices are:\n{}", index, describeDevices(devices)),
                    VK_ERROR_INITIALIZATION_FAILED);
            }
            matches.push_back(index);
        } else {
            const std::string wanted = lower(selector);
            for (std::size_t i = 0; i < devices.size(); ++i) {
                if (lower(devices[i].name).find(wanted) != std::string::npos) {
                    matches.push_back(i);
                }
            }
            if (matches.empty()) {
                return makeError(fmt::format("no Vulkan device's name contains '{}'; the devices are:\n{}", selector,
                                             describeDevices(devices)),
                                 VK_ERROR_INITIALIZATION_FAILED);
            }
        }
        // Of several matching names, the first usable one; an explicit index must itself be usable.
        Result<void> firstProblem;
        for (std::size_t i : matches) {
            Result<void> check = usable(devices[i], minApiVersion);
            if (check.ok()) {
                return i;
            }
            if (firstProblem.ok()) {
                firstProblem = std::move(check);
            }
        }
        return std::move(firstProblem).error();
    }

    std::vector<std::size_t> order(devices.size());
    for (std::size_t i = 0; i < order.size(); ++i) {
        order[i] = i;
    }
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        const PhysicalDeviceInfo& x = devices[a];
        const PhysicalDeviceInfo& y = devices[b];
        if (typeRank(x.type) != typeRank(y.type)) {
            return typeRank(x.type) < typeRank(y.type);
        }
        if (x.apiVersion != y.apiVersion) {
            return x.apiVersion > y.apiVersion;
        }
        return x.deviceLocalBytes > y.deviceLocalBytes;
    });
    std::string problems;
    for (std::size_t i : order) {
        Result<void> check = usable(devices[i], minApiVersion);
        if (check.ok()) {
            return i;
        }
        problems += "  " + check.error().message + "\n";
    }
    return makeError("no usable Vulkan device:\n" + problems +
                         "install mesa-vulkan-drivers for a CPU device, or a current GPU driver",
                     VK_ERROR_INCOMPATIBLE_DRIVER);
}

} // namespace vkface
