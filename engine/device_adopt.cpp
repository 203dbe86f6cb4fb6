// DeviceContext::adopt: vkface on an application's own instance and device (a VR application's, which OpenXR
// gave it), so that the face model and the application's renderer share one device. Everything vkface needs is
// checked before anything is created, and every missing item is named in one error.
#include "engine/device.hpp"

#include <algorithm>
#include <cstring>
#include <fmt/format.h>

namespace vkface {

namespace {

constexpr std::uint32_t kMinAdoptedApiVersion = VK_API_VERSION_1_2;

bool listed(const std::vector<std::string>& names, std::string_view name) {
    return std::find(names.begin(), names.end(), name) != names.end();
}

// The enabled features the application reported, from its VkPhysicalDeviceFeatures2 chain: each feature
// vkface reads may sit in the Vulkan 1.2 struct or in the struct of the extension that introduced it.
struct EnabledFeatures {
    bool timelineSemaphore = false;
    bool shaderFloat16 = false;
};

EnabledFeatures enabledFeatures(const VkPhysicalDeviceFeatures2* chain) {
    EnabledFeatures out;
    for (auto* s = reinterpret_cast<const VkBaseInStructure*>(chain); s; s = s->pNext) {
        switch (s->sType) {
        case VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES: {
            const auto* f = reinterpret_cast<const VkPhysicalDeviceVulkan12Features*>(s);
            out.timelineSemaphore = out.timelineSemaphore || f->timelineSemaphore;
            out.shaderFloat16 = out.shaderFloat16 || f->shaderFloat16;
            break;
        }
        case VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_TIMELINE_SEMAPHORE_FEATURES:
            out.timelineSemaphore =
                out.timelineSemaphore ||
                reinterpret_cast<const VkPhysicalDeviceTimelineSemaphoreFeatures*>(s)->timelineSemaphore;
            break;
        case VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SHADER_FLOAT16_INT8_FEATURES:
            out.shaderFloat16 = out.shaderFloat16 ||
                                reinterpret_cast<const VkPhysicalDeviceShaderFloat16Int8Features*>(s)->shaderFloat16;
            break;
        default:
            break;
        }
    }
    return out;
}

std::string versionText(std::uint32_t version) {
    return fmt::format("{}.{}", VK_API_VERSION_MAJOR(version), VK_API_VERSION_MINOR(version));
}

} // namespace

std::vector<std::string> DeviceContext::requiredAdoptedFeatures() {
    // The public API waits for and signals the application's work through timeline semaphores
    // (include/vkface/vkface.hpp); every Vulkan 1.2 device supports them, but the application must enable them.
    return {"timelineSemaphore"};
}

Result<std::unique_ptr<DeviceContext>> DeviceContext::adopt(const AdoptedDevice& a) {
    if (!a.instance || !a.physicalDevice || !a.device) {
        return makeError("adopting a device needs the application's VkInstance, VkPhysicalDevice and VkDevice; one of "
                         "them is VK_NULL_HANDLE",
                         VK_ERROR_INITIALIZATION_FAILED);
    }
    if (a.getInstanceProcAddr) {
        volkInitializeCustom(a.getInstanceProcAddr);
    } else if (volkGetInstanceVersion() == 0 && volkInitialize() != VK_SUCCESS) {
        return makeError("no Vulkan loader (libvulkan.so.1) could be opened; pass the application's "
                         "vkGetInstanceProcAddr in AdoptedDevice::getInstanceProcAddr",
                         VK_ERROR_INITIALIZATION_FAILED);
    }
    volkLoadInstance(a.instance);

    std::unique_ptr<DeviceContext> context(new DeviceContext());
    context->instanceHandle_ = a.instance;
    context->physicalDevice_ = a.physicalDevice;
    context->deviceHandle_ = VK_NULL_HANDLE; // set once the checks pass, so that a refusal destroys nothing
    VkPhysicalDeviceProperties props;
    vkGetPhysicalDeviceProperties(a.physicalDevice, &props);
    PhysicalDeviceInfo& info = context->info_;
    info.name = props.deviceName;
    info.type = props.deviceType;
    info.apiVersion = props.apiVersion;
    VkPhysicalDeviceMemoryProperties memory;
    vkGetPhysicalDeviceMemoryProperties(a.physicalDevice, &memory);
    for (std::uint32_t i = 0; i < memory.memoryHeapCount; ++i) {
        if (memory.memoryHeaps[i].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT) {
            info.deviceLocalBytes = std::max<std::uint64_t>(info.deviceLocalBytes, memory.memoryHeaps[i].size);
        }
    }
    std::uint32_t familyCount = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(a.physicalDevice, &familyCount, nullptr);
    std::vector<VkQueueFamilyProperties> families(familyCount);
    vkGetPhysicalDeviceQueueFamilyProperties(a.physicalDevice, &familyCount, families.data());

    std::vector<std::string> missing;
    if (a.apiVersion < kMinAdoptedApiVersion) {
        missing.push_back(fmt::format("Vulkan 1.2 in the instance's VkApplicationInfo::apiVersion (it says {})",
                                      versionText(a.apiVersion)));
    }
    if (props.apiVersion < kMinAdoptedApiVersion) {
        missing.push_back(fmt::format("a Vulkan 1.2 device ('{}' has {})", info.name, versionText(props.apiVersion)));
    }
    if (a.queueFamily >= familyCount || !(families[a.queueFamily].queueFlags & VK_QUEUE_COMPUTE_BIT) ||
        a.queueIndex >= families[a.queueFamily].queueCount) {
        missing.push_back(fmt::format("a compute queue (family {}, index {} is not one)", a.queueFamily, a.queueIndex));
    }
    const EnabledFeatures enabled = enabledFeatures(a.enabledFeatures);
    if (!enabled.timelineSemaphore) {
        missing.push_back("the device feature timelineSemaphore (VkPhysicalDeviceVulkan12Features)");
    }
    std::uint32_t extCount = 0;
    vkEnumerateDeviceExtensionProperties(a.physicalDevice, nullptr, &extCount, nullptr);
    std::vector<VkExtensionProperties> available(extCount);
    vkEnumerateDeviceExtensionProperties(a.physicalDevice, nullptr, &extCount, available.data());
    const bool portability = std::any_of(available.begin(), available.end(), [](const VkExtensionProperties& e) {
        return std::strcmp(e.extensionName, "VK_KHR_portability_subset") == 0;
    });
    if (portability && !listed(a.deviceExtensions, "VK_KHR_portability_subset")) {
        missing.push_back("the device extension VK_KHR_portability_subset (this device has it, so Vulkan requires it "
                          "enabled)");
    }
    if (!missing.empty()) {
        std::string list;
        for (const std::string& m : missing) {
            list += fmt::format("\n  - {}", m);
        }
        return makeError(fmt::format("vkface cannot work on the application's device '{}'; enable, when creating it:{}",
                                     info.name, list),
                         VK_ERROR_FEATURE_NOT_PRESENT);
    }

    context->deviceHandle_ = a.device;
    context->queueFamily_ = a.queueFamily;
    vkGetDeviceQueue(a.device, a.queueFamily, a.queueIndex, &context->queue_);
    if (a.queueMutex) {
        context->queueLock_ = a.queueMutex;
    }
    context->features_.debugUtils = listed(a.instanceExtensions, VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
    context->readProperties(a.memoryBudgetBytes);
    context->features_.timestamps =
        context->timestampComputeAndGraphics_ && families[a.queueFamily].timestampValidBits > 0;
    context->features_.fp16Arithmetic = enabled.shaderFloat16;
    VKFACE_TRY(context->createOwnObjects());
    context->cacheDir_ = resolveCacheDir(a.pipelineCacheDir);
    VKFACE_TRY(context->createPipelineCache());
    return context;
}

} // namespace vkface
