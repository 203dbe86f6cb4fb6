// Choice of a physical device, as pure logic over what the driver reports, so it is tested without a GPU.
// Order: discrete GPU, integrated GPU, virtual GPU, CPU driver (lavapipe), then anything else; within a kind
// the newer Vulkan version, then the larger device-local heap. A selector (from --device or VKFACE_DEVICE)
// overrides the order: a decimal index into the driver's list, or a case-insensitive part of the name.
#pragma once

#include "core/result.hpp"

#include <vulkan/vulkan_core.h>

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace vkface {

struct PhysicalDeviceInfo {
    std::string name;
    VkPhysicalDeviceType type = VK_PHYSICAL_DEVICE_TYPE_OTHER;
    std::uint32_t apiVersion = 0;
    std::uint64_t deviceLocalBytes = 0;
    bool hasGraphicsComputeQueue = false;
};

// The index of the chosen device in `devices`, or an error that lists what is there.
Result<std::size_t> selectPhysicalDevice(std::span<const PhysicalDeviceInfo> devices, std::string_view selector,
                                         std::uint32_t minApiVersion);

const char* physicalDeviceTypeName(VkPhysicalDeviceType type);

// "0: llvmpipe (LLVM 15.0.6, 256 bits) [cpu, Vulkan 1.3]" per line.
std::string describeDevices(std::span<const PhysicalDeviceInfo> devices);

} // namespace vkface
