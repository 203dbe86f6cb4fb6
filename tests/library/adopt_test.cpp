// vkface on an application's own device (engine/device_adopt.cpp, include/vkface/vkface.hpp): what is refused,
// and that the application's device is untouched once vkface is gone. The application is the example's
// (examples/application_device.hpp), with validation on and its own messenger: any message fails the test.
#include "engine/device.hpp"

#include "application_device.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace vkface {
namespace {

// The loader unloads the driver when its last instance is destroyed, and the driver's process-lifetime
// allocations then belong to no module that LeakSanitizer's suppressions (tests/lsan.supp) can name. So one
// instance lives as long as this test program (never destroyed: still reachable at exit), keeping the driver
// loaded, as DeviceTest's device does in the other test programs.
class DriverKeptLoaded : public ::testing::Environment {
public:
    void SetUp() override {
        ASSERT_EQ(volkInitialize(), VK_SUCCESS);
        VkApplicationInfo app{.sType = VK_STRUCTURE_TYPE_APPLICATION_INFO, .apiVersion = VK_API_VERSION_1_2};
        // With the validation layer too, which the applications enable: it is unloaded with its last instance.
        const char* layer = "VK_LAYER_KHRONOS_validation";
        VkInstanceCreateInfo info{.sType = VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO,
                                  .pApplicationInfo = &app,
                                  .enabledLayerCount = 1,
                                  .ppEnabledLayerNames = &layer};
        if (vkCreateInstance(&info, nullptr, &instance_) != VK_SUCCESS) {
            info.enabledLayerCount = 0; // no layer installed: then no application enables it either
            ASSERT_EQ(vkCreateInstance(&info, nullptr, &instance_), VK_SUCCESS);
        }
        volkLoadInstanceOnly(instance_);
        std::uint32_t count = 0;
        vkEnumeratePhysicalDevices(instance_, &count, nullptr); // the driver is loaded once it is asked
    }

private:
    VkInstance instance_ = VK_NULL_HANDLE;
};
[[maybe_unused]] ::testing::Environment* const kDriverKeptLoaded =
    ::testing::AddGlobalTestEnvironment(new DriverKeptLoaded);

std::unique_ptr<application::Device> makeApplication(const application::DeviceOptions& options) {
    EXPECT_EQ(volkInitialize(), VK_SUCCESS);
    std::string error;
    std::unique_ptr<application::Device> app = application::Device::create(options, error);
    EXPECT_TRUE(app) << error;
    return app;
}

TEST(AdoptDevice, RefusesADeviceWithoutTimelineSemaphoresNamingTheFeature) {
    auto app = makeApplication({.validation = true, .timelineSemaphore = false});
    ASSERT_TRUE(app);
    Expected<std::unique_ptr<Device>> adopted = Device::adopt(app->vkfaceObjects());
    ASSERT_FALSE(adopted);
    EXPECT_NE(adopted.status().message().find("timelineSemaphore"), std::string::npos) << adopted.status().message();
    EXPECT_EQ(adopted.status().message().find("Vulkan 1.2"), std::string::npos) << adopted.status().message();
    EXPECT_EQ(Device::requiredFeatures(), std::vector<std::string>{"timelineSemaphore"});
    EXPECT_EQ(app->validationMessages.load(), 0);
}

TEST(AdoptDevice, RefusesAVulkan11InstanceNamingEachMissingItem) {
    auto app = makeApplication({.validation = true, .timelineSemaphore = false, .apiVersion = VK_API_VERSION_1_1});
    ASSERT_TRUE(app);
    AdoptedDevice a;
    a.instance = app->instance;
    a.physicalDevice = app->physicalDevice;
    a.device = app->device;
    a.queueFamily = app->queueFamily;
    a.apiVersion = app->apiVersion;
    a.enabledFeatures = &app->features;
    Result<std::unique_ptr<DeviceContext>> adopted = DeviceContext::adopt(a);
    ASSERT_FALSE(adopted);
    const std::string& message = adopted.error().message;
    EXPECT_NE(message.find("Vulkan 1.2 in the instance's VkApplicationInfo::apiVersion (it says 1.1)"),
              std::string::npos)
        << message;
    EXPECT_NE(message.find("timelineSemaphore"), std::string::npos) << message;
    EXPECT_EQ(adopted.error().vkResult, VK_ERROR_FEATURE_NOT_PRESENT);

    a.queueFamily = 99;
    a.apiVersion = VK_API_VERSION_1_2;
    Result<std::unique_ptr<DeviceContext>> wrongQueue = DeviceContext::adopt(a);
    ASSERT_FALSE(wrongQueue);
    EXPECT_NE(wrongQueue.error().message.find("a compute queue (family 99"), std::string::npos)
        << wrongQueue.error().message;
    EXPECT_EQ(app->validationMessages.load(), 0);
}

TEST(AdoptDevice, TracksOnTheApplicationsDeviceWhichWorksAfterVkfaceIsGone) {
    auto app = makeApplication({.validation = true});
    ASSERT_TRUE(app);
    {
        Expected<std::unique_ptr<Device>> device = Device::adopt(app->vkfaceObjects());
        ASSERT_TRUE(device) << device.status().message();
        TrackerOptions options;
        options.models.randomConfig = "small";
        options.mouth = {PixelFormat::Rgb8, 67, 61, 0};
        options.eye = {PixelFormat::Gray8, 35, 31, 0};
        Expected<std::unique_ptr<FaceTracker>> tracker = FaceTracker::create(**device, options);
        ASSERT_TRUE(tracker) << tracker.status().message();
        EXPECT_NE((*tracker)->modelDescription().find("RANDOM WEIGHTS"), std::string::npos);
        std::vector<std::uint8_t> mouth(67 * 61 * 3), eye(35 * 31);
        for (std::size_t i = 0; i < mouth.size(); ++i) {
            mouth[i] = static_cast<std::uint8_t>(i * 7);
        }
        for (std::size_t i = 0; i < eye.size(); ++i) {
            eye[i] = static_cast<std::uint8_t>(i * 3);
        }
        ASSERT_TRUE((*tracker)->setFrames(mouth, eye));
        // A frame of the wrong size is refused, not read past its end.
        EXPECT_FALSE((*tracker)->setFrames(std::span(mouth).first(100), eye));
        ASSERT_TRUE((*tracker)->step());
        Expected<std::vector<float>> weights = (*tracker)->readWeights();
        ASSERT_TRUE(weights) << weights.status().message();
        ASSERT_EQ(weights->size(), FaceTracker::kWeightCount);
        // Random weights: not in [0, 1], but computed (finite, not left at zero).
        for (float w : *weights) {
            EXPECT_TRUE(std::isfinite(w)) << w;
        }
        EXPECT_TRUE(std::any_of(weights->begin(), weights->end(), [](float w) { return w != 0.0f; }));
        const BufferRange range = (*tracker)->weightsBuffer();
        EXPECT_NE(range.buffer, VkBuffer(VK_NULL_HANDLE));
        EXPECT_EQ(range.size, FaceTracker::kWeightCount * sizeof(float));
        EXPECT_EQ(FaceTracker::shapeNames().size(), FaceTracker::kWeightCount);
        EXPECT_EQ(FaceTracker::shapeNames()[0].name, "jawOpen");
    }

    // The application's own work on its device after vkface is destroyed: a fill it reads back.
    VkBufferCreateInfo bufferInfo{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    bufferInfo.size = 256;
    bufferInfo.usage = VK_BUFFER_USAGE_TRANSFER_DST_BIT;
    VkBuffer buffer = VK_NULL_HANDLE;
    ASSERT_EQ(vkCreateBuffer(app->device, &bufferInfo, nullptr, &buffer), VK_SUCCESS);
    VkMemoryRequirements needs;
    vkGetBufferMemoryRequirements(app->device, buffer, &needs);
    VkMemoryAllocateInfo alloc{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    alloc.allocationSize = needs.size;
    alloc.memoryTypeIndex = app->memoryType(needs.memoryTypeBits,
                                            VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT);
    VkDeviceMemory memory = VK_NULL_HANDLE;
    ASSERT_EQ(vkAllocateMemory(app->device, &alloc, nullptr, &memory), VK_SUCCESS);
    ASSERT_EQ(vkBindBufferMemory(app->device, buffer, memory, 0), VK_SUCCESS);
    VkCommandPoolCreateInfo poolInfo{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    poolInfo.queueFamilyIndex = app->queueFamily;
    VkCommandPool pool = VK_NULL_HANDLE;
    ASSERT_EQ(vkCreateCommandPool(app->device, &poolInfo, nullptr, &pool), VK_SUCCESS);
    VkCommandBufferAllocateInfo cmdInfo{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    cmdInfo.commandPool = pool;
    cmdInfo.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    cmdInfo.commandBufferCount = 1;
    VkCommandBuffer cmd = VK_NULL_HANDLE;
    ASSERT_EQ(vkAllocateCommandBuffers(app->device, &cmdInfo, &cmd), VK_SUCCESS);
    VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    ASSERT_EQ(vkBeginCommandBuffer(cmd, &begin), VK_SUCCESS);
    vkCmdFillBuffer(cmd, buffer, 0, 256, 0x01020304u);
    VkMemoryBarrier toHost{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    toHost.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    toHost.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
    vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &toHost, 0, nullptr, 0,
                         nullptr);
    ASSERT_EQ(vkEndCommandBuffer(cmd), VK_SUCCESS);
    VkSubmitInfo submit{VK_STRUCTURE_TYPE_SUBMIT_INFO};
    submit.commandBufferCount = 1;
    submit.pCommandBuffers = &cmd;
    ASSERT_EQ(vkQueueSubmit(app->queue, 1, &submit, VK_NULL_HANDLE), VK_SUCCESS);
    ASSERT_EQ(vkQueueWaitIdle(app->queue), VK_SUCCESS);
    void* mapped = nullptr;
    ASSERT_EQ(vkMapMemory(app->device, memory, 0, 256, 0, &mapped), VK_SUCCESS);
    for (std::size_t i = 0; i < 64; ++i) {
        EXPECT_EQ(static_cast<const std::uint32_t*>(mapped)[i], 0x01020304u) << i;
    }
    vkUnmapMemory(app->device, memory);
    vkDestroyCommandPool(app->device, pool, nullptr);
    vkDestroyBuffer(app->device, buffer, nullptr);
    vkFreeMemory(app->device, memory, nullptr);
    EXPECT_EQ(app->validationMessages.load(), 0);
}

// Frames the application wrote into its own buffer give the weights the same frames give from host memory.
TEST(AdoptDevice, FramesFromTheApplicationsBufferMatchHostFrames) {
    auto app = makeApplication({.validation = true});
    ASSERT_TRUE(app);
    constexpr std::size_t kMouth = 67 * 61 * 3, kEye = 35 * 31;
    VkBufferCreateInfo bufferInfo{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    bufferInfo.size = 256 + kMouth + kEye;
    bufferInfo.usage = VK_BUFFER_USAGE_TRANSFER_SRC_BIT;
    VkBuffer buffer = VK_NULL_HANDLE;
    ASSERT_EQ(vkCreateBuffer(app->device, &bufferInfo, nullptr, &buffer), VK_SUCCESS);
    VkMemoryRequirements needs;
    vkGetBufferMemoryRequirements(app->device, buffer, &needs);
    VkMemoryAllocateInfo alloc{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    alloc.allocationSize = needs.size;
    alloc.memoryTypeIndex = app->memoryType(needs.memoryTypeBits,
                                            VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT);
    VkDeviceMemory memory = VK_NULL_HANDLE;
    ASSERT_EQ(vkAllocateMemory(app->device, &alloc, nullptr, &memory), VK_SUCCESS);
    ASSERT_EQ(vkBindBufferMemory(app->device, buffer, memory, 0), VK_SUCCESS);
    void* mapped = nullptr;
    ASSERT_EQ(vkMapMemory(app->device, memory, 0, VK_WHOLE_SIZE, 0, &mapped), VK_SUCCESS);
    // The eye frame first, the mouth frame after it at an odd offset, as an application may lay them out.
    auto* bytes = static_cast<std::uint8_t*>(mapped);
    std::vector<std::uint8_t> mouth(kMouth), eye(kEye);
    for (std::size_t i = 0; i < kMouth; ++i) {
        mouth[i] = bytes[kEye + 3 + i] = static_cast<std::uint8_t>(i * 5 + i / 200);
    }
    for (std::size_t i = 0; i < kEye; ++i) {
        eye[i] = bytes[i] = static_cast<std::uint8_t>(i * 11);
    }
    {
        Expected<std::unique_ptr<Device>> device = Device::adopt(app->vkfaceObjects());
        ASSERT_TRUE(device) << device.status().message();
        TrackerOptions options;
        options.models.randomConfig = "small";
        options.mouth = {PixelFormat::Rgb8, 67, 61, 0};
        options.eye = {PixelFormat::Gray8, 35, 31, 0};
        Expected<std::unique_ptr<FaceTracker>> fromHost = FaceTracker::create(**device, options);
        Expected<std::unique_ptr<FaceTracker>> fromBuffer = FaceTracker::create(**device, options);
        ASSERT_TRUE(fromHost && fromBuffer);
        ASSERT_TRUE((*fromHost)->setFrames(mouth, eye));
        ASSERT_TRUE((*fromHost)->step());
        const Status set =
            (*fromBuffer)->setFrames(BufferRange{buffer, kEye + 3, kMouth}, BufferRange{buffer, 0, kEye});
        ASSERT_TRUE(set) << set.message();
        ASSERT_TRUE((*fromBuffer)->step());
        Expected<std::vector<float>> a = (*fromHost)->readWeights(), b = (*fromBuffer)->readWeights();
        ASSERT_TRUE(a && b);
        EXPECT_EQ(*a, *b);
        EXPECT_FALSE((*fromBuffer)->setFrames(BufferRange{buffer, 0, 0}, BufferRange{buffer, 0, kEye}));
    }
    vkUnmapMemory(app->device, memory);
    vkDestroyBuffer(app->device, buffer, nullptr);
    vkFreeMemory(app->device, memory, nullptr);
    EXPECT_EQ(app->validationMessages.load(), 0);
}

} // namespace
} // namespace vkface
