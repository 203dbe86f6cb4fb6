#include "engine/device_select.hpp"

#include <gtest/gtest.h>

namespace vkface {
namespace {

PhysicalDeviceInfo dev(std::string name, VkPhysicalDeviceType type, std::uint32_t api = VK_API_VERSION_1_3,
                       std::uint64_t bytes = 1ull << 30, bool queue = true) {
    return PhysicalDeviceInfo{std::move(name), type, api, bytes, queue};
}

TEST(DeviceSelect, PrefersDiscreteThenIntegratedThenCpu) {
    const std::vector<PhysicalDeviceInfo> devices = {
        dev("llvmpipe", VK_PHYSICAL_DEVICE_TYPE_CPU),
        dev("Intel(R) UHD Graphics", VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU),
        dev("AMD Radeon RX 7600", VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU),
    };
    EXPECT_EQ(selectPhysicalDevice(devices, "", VK_API_VERSION_1_2).value(), 2u);
    const std::vector<PhysicalDeviceInfo> noDiscrete(devices.begin(), devices.begin() + 2);
    EXPECT_EQ(selectPhysicalDevice(noDiscrete, "", VK_API_VERSION_1_2).value(), 1u);
}

TEST(DeviceSelect, SkipsDevicesThatCannotRunVkface) {
    const std::vector<PhysicalDeviceInfo> devices = {
        dev("old GPU", VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU, VK_API_VERSION_1_1),
        dev("compute-only GPU", VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU, VK_API_VERSION_1_3, 1ull << 33, false),
        dev("llvmpipe", VK_PHYSICAL_DEVICE_TYPE_CPU),
    };
    EXPECT_EQ(selectPhysicalDevice(devices, "", VK_API_VERSION_1_2).value(), 2u);
}

TEST(DeviceSelect, AmongEqualKindsPrefersNewerApiThenMoreMemory) {
    const std::vector<PhysicalDeviceInfo> devices = {
        dev("a", VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU, VK_API_VERSION_1_2, 8ull << 30),
        dev("b", VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU, VK_API_VERSION_1_3, 4ull << 30),
        dev("c", VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU, VK_API_VERSION_1_3, 16ull << 30),
    };
    EXPECT_EQ(selectPhysicalDevice(devices, "", VK_API_VERSION_1_2).value(), 2u);
}

TEST(DeviceSelect, SelectorByIndexOrName) {
    const std::vector<PhysicalDeviceInfo> devices = {
        dev("AMD Radeon RX 7600", VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU),
        dev("llvmpipe (LLVM 15.0.6, 256 bits)", VK_PHYSICAL_DEVICE_TYPE_CPU),
    };
    EXPECT_EQ(selectPhysicalDevice(devices, "1", VK_API_VERSION_1_2).value(), 1u);
    EXPECT_EQ(selectPhysicalDevice(devices, "LLVMpipe", VK_API_VERSION_1_2).value(), 1u);
    EXPECT_EQ(selectPhysicalDevice(devices, "radeon", VK_API_VERSION_1_2).value(), 0u);
}

TEST(DeviceSelect, BadSelectorListsTheDevices) {
    const std::vector<PhysicalDeviceInfo> devices = {dev("llvmpipe", VK_PHYSICAL_DEVICE_TYPE_CPU)};
    auto byIndex = selectPhysicalDevice(devices, "4", VK_API_VERSION_1_2);
    ASSERT_FALSE(byIndex);
    EXPECT_NE(byIndex.error().message.find("no Vulkan device 4"), std::string::npos);
    EXPECT_NE(byIndex.error().message.find("0: llvmpipe"), std::string::npos);
    auto byName = selectPhysicalDevice(devices, "geforce", VK_API_VERSION_1_2);
    ASSERT_FALSE(byName);
    EXPECT_NE(byName.error().message.find("'geforce'"), std::string::npos);
    EXPECT_NE(byName.error().message.find("0: llvmpipe"), std::string::npos);
}

TEST(DeviceSelect, ExplicitChoiceOfAnUnusableDeviceSaysWhy) {
    const std::vector<PhysicalDeviceInfo> devices = {
        dev("old GPU", VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU, VK_API_VERSION_1_1),
        dev("llvmpipe", VK_PHYSICAL_DEVICE_TYPE_CPU),
    };
    auto r = selectPhysicalDevice(devices, "0", VK_API_VERSION_1_2);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("supports Vulkan 1.1"), std::string::npos) << r.error().message;
}

TEST(DeviceSelect, NoDevicesTellsWhatToInstall) {
    auto r = selectPhysicalDevice({}, "", VK_API_VERSION_1_2);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("install mesa-vulkan-drivers, or a GPU driver"), std::string::npos);
}

} // namespace
} // namespace vkface
