#include "engine/device.hpp"

#include <cstdlib>
#include <gtest/gtest.h>

namespace vkface {
namespace {

// Run by the ctest entry engine.NoDriverInstalled, which points the loader at no driver at all.
TEST(NoDriver, DeviceCreationFailsWithAdvice) {
    ASSERT_NE(std::getenv("VK_DRIVER_FILES"), nullptr) << "run through ctest (engine.NoDriverInstalled)";
    auto device = DeviceContext::create();
    ASSERT_FALSE(device);
    const std::string& message = device.error().message;
    EXPECT_NE(message.find("mesa-vulkan-drivers"), std::string::npos) << message;
}

} // namespace
} // namespace vkface
