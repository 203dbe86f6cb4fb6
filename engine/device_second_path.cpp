// DeviceContext::openSecondPath: a second way to submit work to the same physical device, so that a short,
// frequent job (the live pipeline's eye network) does not queue behind long ones (the avatar's render). A
// second queue of the device runs beside the first on a GPU; lavapipe has one queue a device, but executes
// each VkDevice's queue on a thread of its own, so there a second VkDevice is what runs in parallel.
#include "engine/device.hpp"

#include <fmt/format.h>

namespace vkface {

Result<std::unique_ptr<DeviceContext>> DeviceContext::openSecondPath() {
    if (adopted()) {
        return makeError("a second submission path is not made on an application's adopted device (the application "
                         "owns its queues)");
    }
    if (secondPath_) {
        return makeError("a second submission path cannot open another one; open it from the first context");
    }
    if (openSecondPaths_.load() > 0) {
        return makeError("this device context already has its second submission path open");
    }
    std::unique_ptr<DeviceContext> second(new DeviceContext());
    second->parent_ = this;
    openSecondPaths_.fetch_add(1); // given back by its destructor, also when it is not finished here
    second->instanceHandle_ = instanceHandle_;
    second->physicalDevice_ = physicalDevice_;
    second->info_ = info_;
    second->validation_ = validation_;
    second->features_.debugUtils = features_.debugUtils;
    second->cacheDir_ = cacheDir_;
    if (spareQueue_) {
        // The same VkDevice: its pipeline cache is shared (Vulkan synchronises a cache internally), memory is
        // counted against the one budget, and the queue has a lock of its own.
        second->secondPath_ = SecondPath::Queue;
        second->deviceHandle_ = deviceHandle_;
        second->queue_ = spareQueue_;
        second->queueFamily_ = spareQueueFamily_;
        second->readProperties(requestedBudget_);
        std::uint32_t familyCount = 0;
        vkGetPhysicalDeviceQueueFamilyProperties(physicalDevice_, &familyCount, nullptr);
        std::vector<VkQueueFamilyProperties> families(familyCount);
        vkGetPhysicalDeviceQueueFamilyProperties(physicalDevice_, &familyCount, families.data());
        second->features_.timestamps =
            second->timestampComputeAndGraphics_ && families[spareQueueFamily_].timestampValidBits > 0;
        second->features_.fp16Arithmetic = features_.fp16Arithmetic;
        second->borrowedPipelineCache_ = pipelineCache();
        VKFACE_TRY(second->createOwnObjects());
    } else {
        second->secondPath_ = SecondPath::Device;
        DeviceOptions options;
        options.enableFp16 = enableFp16_;
        options.memoryBudgetBytes = requestedBudget_;
        if (Result<void> made = second->createDevice(options); !made) {
            return Error(made.error()).context("creating a second Vulkan device for a second submission path");
        }
        second->cacheFileTag_ = "-second-device";
        VKFACE_TRY(second->createPipelineCache());
    }
    return second;
}

} // namespace vkface
