// What a VR application already has before it meets vkface: its own Vulkan instance and device, created the
// way applications create them (with the validation layer when asked, its own debug messenger, the features
// it needs enabled), and what vkface::Device::adopt needs to know of them. The example (face_tracker.cpp)
// and vkface's tests (tests/library/) share it. Include <vulkan/vulkan.h> (or volk.h) before it.
#pragma once

#include <vkface/vkface.hpp>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstring>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace application {

struct DeviceOptions {
    bool validation = false;       // VK_LAYER_KHRONOS_validation with synchronization checks
    bool timelineSemaphore = true; // what vkface needs; off to see the refusal
    std::uint32_t apiVersion = VK_API_VERSION_1_2;
};

class Device {
public:
    // Null, with the reason in `error`, when the machine cannot give what was asked.
    static std::unique_ptr<Device> create(const DeviceOptions& options, std::string& error);
    Device(const Device&) = delete;
    Device& operator=(const Device&) = delete;
    ~Device() {
        if (device) {
            vkDestroyDevice(device, nullptr);
        }
        if (messenger) {
            destroyMessenger_(instance, messenger, nullptr);
        }
        if (instance) {
            vkDestroyInstance(instance, nullptr);
        }
    }

    // What vkface is told of these objects.
    vkface::VulkanObjects vkfaceObjects() {
        vkface::VulkanObjects o;
        o.instance = instance;
        o.physicalDevice = physicalDevice;
        o.device = device;
        o.queueFamily = queueFamily;
        o.queueIndex = 0;
        o.apiVersion = apiVersion;
        o.enabledFeatures = &features;
        o.instanceExtensions = instanceExtensions;
        o.deviceExtensions = deviceExtensions;
        o.queueMutex = &queueMutex;
        return o;
    }

    // A memory type with `flags` among `typeBits`, or UINT32_MAX.
    std::uint32_t memoryType(std::uint32_t typeBits, VkMemoryPropertyFlags flags) const {
        VkPhysicalDeviceMemoryProperties memory;
        vkGetPhysicalDeviceMemoryProperties(physicalDevice, &memory);
        for (std::uint32_t i = 0; i < memory.memoryTypeCount; ++i) {
            if ((typeBits & (1u << i)) && (memory.memoryTypes[i].propertyFlags & flags) == flags) {
                return i;
            }
        }
        return UINT32_MAX;
    }

    VkInstance instance = VK_NULL_HANDLE;
    VkDebugUtilsMessengerEXT messenger = VK_NULL_HANDLE;
    VkPhysicalDevice physicalDevice = VK_NULL_HANDLE;
    VkDevice device = VK_NULL_HANDLE;
    VkQueue queue = VK_NULL_HANDLE;
    std::uint32_t queueFamily = 0;
    std::uint32_t apiVersion = 0;
    VkPhysicalDeviceVulkan12Features features12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
    VkPhysicalDeviceFeatures2 features{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
    std::vector<std::string> instanceExtensions;
    std::vector<std::string> deviceExtensions;
    // The application's own lock of its queue, which vkface takes around its submissions too.
    std::mutex queueMutex;
    std::atomic<int> validationMessages{0};

private:
    Device() = default;
    PFN_vkDestroyDebugUtilsMessengerEXT destroyMessenger_ = nullptr; // an extension's: from the instance
    static VKAPI_ATTR VkBool32 VKAPI_CALL onMessage(VkDebugUtilsMessageSeverityFlagBitsEXT,
                                                    VkDebugUtilsMessageTypeFlagsEXT,
                                                    const VkDebugUtilsMessengerCallbackDataEXT* data, void* self) {
        static_cast<Device*>(self)->validationMessages.fetch_add(1);
        std::fprintf(stderr, "application: validation: %s\n", data && data->pMessage ? data->pMessage : "?");
        return VK_FALSE;
    }
};

inline bool hasExtension(const std::vector<VkExtensionProperties>& list, const char* name) {
    return std::any_of(list.begin(), list.end(),
                       [&](const VkExtensionProperties& e) { return std::strcmp(e.extensionName, name) == 0; });
}

inline std::unique_ptr<Device> Device::create(const DeviceOptions& options, std::string& error) {
    std::unique_ptr<Device> d(new Device());
    d->apiVersion = options.apiVersion;

    std::vector<const char*> layers;
    std::vector<const char*> extensions;
    if (options.validation) {
        layers.push_back("VK_LAYER_KHRONOS_validation");
        extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
        extensions.push_back(VK_EXT_VALIDATION_FEATURES_EXTENSION_NAME);
    }
    VkDebugUtilsMessengerCreateInfoEXT messengerInfo{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
    messengerInfo.messageSeverity =
        VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
    messengerInfo.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                                VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                                VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
    messengerInfo.pfnUserCallback = &Device::onMessage;
    messengerInfo.pUserData = d.get();
    VkValidationFeatureEnableEXT sync = VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT;
    VkValidationFeaturesEXT validationFeatures{VK_STRUCTURE_TYPE_VALIDATION_FEATURES_EXT};
    validationFeatures.pNext = &messengerInfo;
    validationFeatures.enabledValidationFeatureCount = 1;
    validationFeatures.pEnabledValidationFeatures = &sync;

    VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
    app.pApplicationName = "vkface example application";
    app.apiVersion = options.apiVersion;
    VkInstanceCreateInfo instanceInfo{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
    instanceInfo.pNext = options.validation ? &validationFeatures : nullptr;
    instanceInfo.pApplicationInfo = &app;
    instanceInfo.enabledLayerCount = static_cast<std::uint32_t>(layers.size());
    instanceInfo.ppEnabledLayerNames = layers.data();
    instanceInfo.enabledExtensionCount = static_cast<std::uint32_t>(extensions.size());
    instanceInfo.ppEnabledExtensionNames = extensions.data();
    if (VkResult r = vkCreateInstance(&instanceInfo, nullptr, &d->instance); r != VK_SUCCESS) {
        error = "vkCreateInstance failed (" + std::to_string(r) + ")" +
                (options.validation ? "; is vulkan-validationlayers installed?" : "");
        return nullptr;
    }
#ifdef VOLK_H_
    volkLoadInstance(d->instance);
#endif
    for (const char* e : extensions) {
        d->instanceExtensions.push_back(e);
    }
    if (options.validation) {
        auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
            vkGetInstanceProcAddr(d->instance, "vkCreateDebugUtilsMessengerEXT"));
        d->destroyMessenger_ = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
            vkGetInstanceProcAddr(d->instance, "vkDestroyDebugUtilsMessengerEXT"));
        if (!create || !d->destroyMessenger_ ||
            create(d->instance, &messengerInfo, nullptr, &d->messenger) != VK_SUCCESS) {
            error = "creating the debug messenger failed";
            return nullptr;
        }
    }

    // The first device with a queue for both graphics and compute: the one the application renders with.
    std::uint32_t count = 0;
    vkEnumeratePhysicalDevices(d->instance, &count, nullptr);
    std::vector<VkPhysicalDevice> devices(count);
    vkEnumeratePhysicalDevices(d->instance, &count, devices.data());
    bool found = false;
    for (VkPhysicalDevice p : devices) {
        std::uint32_t familyCount = 0;
        vkGetPhysicalDeviceQueueFamilyProperties(p, &familyCount, nullptr);
        std::vector<VkQueueFamilyProperties> families(familyCount);
        vkGetPhysicalDeviceQueueFamilyProperties(p, &familyCount, families.data());
        for (std::uint32_t i = 0; i < familyCount && !found; ++i) {
            const VkQueueFlags wanted = VK_QUEUE_GRAPHICS_BIT | VK_QUEUE_COMPUTE_BIT;
            if ((families[i].queueFlags & wanted) == wanted) {
                d->physicalDevice = p;
                d->queueFamily = i;
                found = true;
            }
        }
    }
    if (!found) {
        error = "no Vulkan device with a graphics and compute queue";
        return nullptr;
    }

    std::uint32_t extCount = 0;
    vkEnumerateDeviceExtensionProperties(d->physicalDevice, nullptr, &extCount, nullptr);
    std::vector<VkExtensionProperties> available(extCount);
    vkEnumerateDeviceExtensionProperties(d->physicalDevice, nullptr, &extCount, available.data());
    std::vector<const char*> deviceExtensions;
    if (hasExtension(available, "VK_KHR_portability_subset")) {
        deviceExtensions.push_back("VK_KHR_portability_subset");
    }
    for (const char* e : deviceExtensions) {
        d->deviceExtensions.push_back(e);
    }
    // The Vulkan 1.2 features struct belongs only to a 1.2 device.
    d->features12.timelineSemaphore = options.timelineSemaphore ? VK_TRUE : VK_FALSE;
    d->features.pNext = options.apiVersion >= VK_API_VERSION_1_2 ? &d->features12 : nullptr;

    const float priority = 1.0f;
    VkDeviceQueueCreateInfo queueInfo{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
    queueInfo.queueFamilyIndex = d->queueFamily;
    queueInfo.queueCount = 1;
    queueInfo.pQueuePriorities = &priority;
    VkDeviceCreateInfo deviceInfo{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
    deviceInfo.pNext = &d->features;
    deviceInfo.queueCreateInfoCount = 1;
    deviceInfo.pQueueCreateInfos = &queueInfo;
    deviceInfo.enabledExtensionCount = static_cast<std::uint32_t>(deviceExtensions.size());
    deviceInfo.ppEnabledExtensionNames = deviceExtensions.data();
    if (VkResult r = vkCreateDevice(d->physicalDevice, &deviceInfo, nullptr, &d->device); r != VK_SUCCESS) {
        error = "vkCreateDevice failed (" + std::to_string(r) + ")";
        return nullptr;
    }
    vkGetDeviceQueue(d->device, d->queueFamily, 0, &d->queue);
    return d;
}

} // namespace application
