#include "engine/device.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <dlfcn.h>
#include <fmt/format.h>

namespace vkface {

namespace {

constexpr std::uint32_t kMinApiVersion = VK_API_VERSION_1_2;
constexpr const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";
constexpr std::uint64_t kFenceTimeoutNs = 300ull * 1000 * 1000 * 1000;
constexpr VkQueueFlags kGraphicsCompute = VK_QUEUE_GRAPHICS_BIT | VK_QUEUE_COMPUTE_BIT;

std::string envOr(const char* name, std::string fallback = {}) {
    const char* value = std::getenv(name);
    return value && *value ? std::string(value) : std::move(fallback);
}

Result<void> initializeLoader(const std::string& requestedPath) {
    const std::string path = requestedPath.empty() ? envOr("VKFACE_VULKAN_LOADER") : requestedPath;
    if (path.empty()) {
        if (volkInitialize() != VK_SUCCESS) {
            return makeError("no Vulkan loader (libvulkan.so.1) on this system; install libvulkan1 and "
                             "mesa-vulkan-drivers, or a GPU driver",
                             VK_ERROR_INITIALIZATION_FAILED);
        }
        return {};
    }
    // The handle stays open for the life of the process, as volk's own does: function pointers point into it.
    void* library = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        return makeError(fmt::format("could not load the Vulkan loader '{}' ({}); install libvulkan1, or unset "
                                     "VKFACE_VULKAN_LOADER to use the system's",
                                     path, dlerror()),
                         VK_ERROR_INITIALIZATION_FAILED);
    }
    auto getProc = reinterpret_cast<PFN_vkGetInstanceProcAddr>(dlsym(library, "vkGetInstanceProcAddr"));
    if (!getProc) {
        return makeError(fmt::format("'{}' is not a Vulkan loader: it has no vkGetInstanceProcAddr", path),
                         VK_ERROR_INITIALIZATION_FAILED);
    }
    volkInitializeCustom(getProc);
    return {};
}

bool hasExtension(const std::vector<VkExtensionProperties>& list, const char* name) {
    return std::any_of(list.begin(), list.end(),
                       [&](const VkExtensionProperties& e) { return std::strcmp(e.extensionName, name) == 0; });
}

std::vector<VkExtensionProperties> instanceExtensions(const char* layer) {
    std::uint32_t count = 0;
    if (vkEnumerateInstanceExtensionProperties(layer, &count, nullptr) != VK_SUCCESS) {
        return {};
    }
    std::vector<VkExtensionProperties> out(count);
    if (vkEnumerateInstanceExtensionProperties(layer, &count, out.data()) != VK_SUCCESS) {
        return {};
    }
    out.resize(count);
    return out;
}

Validation validationFromEnvironment(Validation requested) {
    const std::string env = envOr("VKFACE_VALIDATION");
    if (env == "sync" || env == "synchronization") {
        return Validation::Synchronization;
    }
    if (env == "1" || env == "on" || env == "true") {
        return std::max(requested, Validation::On);
    }
    if (env == "0" || env == "off") {
        return Validation::Off;
    }
    return requested;
}

} // namespace

std::filesystem::path DeviceContext::resolveCacheDir(const std::filesystem::path& requested) {
    if (!requested.empty()) {
        return requested;
    }
    if (std::string dir = envOr("VKFACE_CACHE_DIR"); !dir.empty()) {
        return dir;
    }
    if (std::string xdg = envOr("XDG_CACHE_HOME"); !xdg.empty()) {
        return std::filesystem::path(xdg) / "vkface";
    }
    if (std::string home = envOr("HOME"); !home.empty()) {
        return std::filesystem::path(home) / ".cache" / "vkface";
    }
    return "none";
}

Result<std::unique_ptr<DeviceContext>> DeviceContext::create(const DeviceOptions& options) {
    VKFACE_TRY(initializeLoader(options.loaderPath));
    std::unique_ptr<DeviceContext> context(new DeviceContext());
    context->onValidationMessage_ = options.onValidationMessage;
    VKFACE_TRY(context->createInstance(options));
    VKFACE_TRY(context->choosePhysicalDevice(options));
    VKFACE_TRY(context->createDevice(options));
    context->cacheDir_ = resolveCacheDir(options.pipelineCacheDir);
    VKFACE_TRY(context->createPipelineCache());
    return context;
}

VKAPI_ATTR VkBool32 VKAPI_CALL DeviceContext::onDebugMessage(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                             VkDebugUtilsMessageTypeFlagsEXT,
                                                             const VkDebugUtilsMessengerCallbackDataEXT* data,
                                                             void* self) {
    auto* context = static_cast<DeviceContext*>(self);
    context->validationMessages_.fetch_add(1);
    ValidationMessage message{severity, data && data->pMessage ? data->pMessage : "(no text)"};
    if (context->onValidationMessage_) {
        context->onValidationMessage_(message);
    } else {
        std::fprintf(stderr, "vkface: validation %s: %s\n",
                     severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT ? "error" : "warning",
                     message.text.c_str());
    }
    return VK_FALSE;
}

Result<void> DeviceContext::createInstance(const DeviceOptions& options) {
    validation_ = validationFromEnvironment(options.validation);

    std::uint32_t loaderVersion = VK_API_VERSION_1_0;
    if (vkEnumerateInstanceVersion) {
        VK_TRY(vkEnumerateInstanceVersion(&loaderVersion), "vkEnumerateInstanceVersion");
    }
    if (loaderVersion < kMinApiVersion) {
        return makeError(fmt::format("the Vulkan loader supports Vulkan {}.{}, but vkface needs 1.2; update libvulkan1",
                                     VK_API_VERSION_MAJOR(loaderVersion), VK_API_VERSION_MINOR(loaderVersion)),
                         VK_ERROR_INCOMPATIBLE_DRIVER);
    }

    const std::vector<VkExtensionProperties> available = instanceExtensions(nullptr);
    std::vector<const char*> extensions;
    std::vector<const char*> layers;
    if (hasExtension(available, VK_EXT_DEBUG_UTILS_EXTENSION_NAME)) {
        extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
        features_.debugUtils = true;
    }
    VkInstanceCreateFlags flags = 0;
    if (hasExtension(available, VK_KHR_PORTABILITY_ENUMERATION_EXTENSION_NAME)) {
        extensions.push_back(VK_KHR_PORTABILITY_ENUMERATION_EXTENSION_NAME);
        flags |= VK_INSTANCE_CREATE_ENUMERATE_PORTABILITY_BIT_KHR;
    }
    for (const std::string& name : options.instanceExtensions) {
        if (!hasExtension(available, name.c_str())) {
            return makeError(fmt::format("the Vulkan instance extension {} is not available; a window needs the "
                                         "platform's surface extension (is a display server running?)",
                                         name),
                             VK_ERROR_EXTENSION_NOT_PRESENT);
        }
        extensions.push_back(name.c_str());
    }

    VkValidationFeatureEnableEXT syncValidation = VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT;
    VkValidationFeaturesEXT validationFeatures{VK_STRUCTURE_TYPE_VALIDATION_FEATURES_EXT};
    validationFeatures.enabledValidationFeatureCount = 1;
    validationFeatures.pEnabledValidationFeatures = &syncValidation;

    VkDebugUtilsMessengerCreateInfoEXT messengerInfo{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
    messengerInfo.messageSeverity =
        VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
    messengerInfo.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                                VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                                VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
    messengerInfo.pfnUserCallback = &DeviceContext::onDebugMessage;
    messengerInfo.pUserData = this;

    const void* next = nullptr;
    if (validation_ != Validation::Off) {
        std::uint32_t layerCount = 0;
        vkEnumerateInstanceLayerProperties(&layerCount, nullptr);
        std::vector<VkLayerProperties> available_layers(layerCount);
        vkEnumerateInstanceLayerProperties(&layerCount, available_layers.data());
        const bool found = std::any_of(available_layers.begin(), available_layers.end(),
                                       [](const auto& l) { return std::strcmp(l.layerName, kValidationLayer) == 0; });
        if (!found) {
            return makeError("validation was asked for, but the Khronos validation layer is not installed; install "
                             "vulkan-validationlayers, or run without validation",
                             VK_ERROR_LAYER_NOT_PRESENT);
        }
        if (!features_.debugUtils) {
            return makeError("validation needs VK_EXT_debug_utils, which this Vulkan loader lacks; update libvulkan1",
                             VK_ERROR_EXTENSION_NOT_PRESENT);
        }
        layers.push_back(kValidationLayer);
        messengerInfo.pNext = nullptr;
        next = &messengerInfo;
        if (validation_ == Validation::Synchronization &&
            hasExtension(instanceExtensions(kValidationLayer), VK_EXT_VALIDATION_FEATURES_EXTENSION_NAME)) {
            extensions.push_back(VK_EXT_VALIDATION_FEATURES_EXTENSION_NAME);
            validationFeatures.pNext = &messengerInfo;
            next = &validationFeatures;
        }
    }

    VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
    app.pApplicationName = options.applicationName.c_str();
    app.applicationVersion = VK_MAKE_API_VERSION(0, 0, 1, 0);
    app.pEngineName = "vkface";
    app.engineVersion = VK_MAKE_API_VERSION(0, 0, 1, 0);
    app.apiVersion = std::min<std::uint32_t>(loaderVersion, VK_API_VERSION_1_3);

    VkInstanceCreateInfo info{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
    info.pNext = next;
    info.flags = flags;
    info.pApplicationInfo = &app;
    info.enabledLayerCount = static_cast<std::uint32_t>(layers.size());
    info.ppEnabledLayerNames = layers.data();
    info.enabledExtensionCount = static_cast<std::uint32_t>(extensions.size());
    info.ppEnabledExtensionNames = extensions.data();
    VkInstance instance = VK_NULL_HANDLE;
    VK_TRY(vkCreateInstance(&info, nullptr, &instance), "creating the Vulkan instance");
    instance_ = UniqueInstance(instance);
    instanceHandle_ = instance;
    volkLoadInstance(instance);

    if (validation_ != Validation::Off) {
        VkDebugUtilsMessengerEXT messenger = VK_NULL_HANDLE;
        VK_TRY(vkCreateDebugUtilsMessengerEXT(instance, &messengerInfo, nullptr, &messenger),
               "creating the validation messenger");
        messenger_ = UniqueDebugMessenger(instance, messenger);
    }
    return {};
}

Result<void> DeviceContext::choosePhysicalDevice(const DeviceOptions& options) {
    std::uint32_t count = 0;
    VkResult r = vkEnumeratePhysicalDevices(instanceHandle_, &count, nullptr);
    if (r != VK_SUCCESS && r != VK_INCOMPLETE) {
        return vkError(r, "listing Vulkan devices");
    }
    std::vector<VkPhysicalDevice> devices(count);
    if (count > 0) {
        VK_TRY(vkEnumeratePhysicalDevices(instanceHandle_, &count, devices.data()), "listing Vulkan devices");
    }
    std::vector<PhysicalDeviceInfo> infos;
    for (VkPhysicalDevice device : devices) {
        VkPhysicalDeviceProperties props;
        vkGetPhysicalDeviceProperties(device, &props);
        VkPhysicalDeviceMemoryProperties memory;
        vkGetPhysicalDeviceMemoryProperties(device, &memory);
        std::uint32_t familyCount = 0;
        vkGetPhysicalDeviceQueueFamilyProperties(device, &familyCount, nullptr);
        std::vector<VkQueueFamilyProperties> families(familyCount);
        vkGetPhysicalDeviceQueueFamilyProperties(device, &familyCount, families.data());

        PhysicalDeviceInfo info;
        info.name = props.deviceName;
        info.type = props.deviceType;
        info.apiVersion = props.apiVersion;
        for (std::uint32_t i = 0; i < memory.memoryHeapCount; ++i) {
            if (memory.memoryHeaps[i].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT) {
                info.deviceLocalBytes = std::max<std::uint64_t>(info.deviceLocalBytes, memory.memoryHeaps[i].size);
            }
        }
        info.hasGraphicsComputeQueue = std::any_of(families.begin(), families.end(), [](const auto& f) {
            return (f.queueFlags & kGraphicsCompute) == kGraphicsCompute && f.queueCount > 0;
        });
        infos.push_back(std::move(info));
    }

    const std::string selector = options.deviceSelector.empty() ? envOr("VKFACE_DEVICE") : options.deviceSelector;
    VKFACE_ASSIGN(std::size_t chosen, selectPhysicalDevice(infos, selector, kMinApiVersion));
    physicalDevice_ = devices[chosen];
    info_ = infos[chosen];
    return {};
}

void DeviceContext::readProperties(std::uint64_t memoryBudgetBytes) {
    VkPhysicalDeviceDriverProperties driver{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES};
    VkPhysicalDeviceVulkan11Properties props11{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_1_PROPERTIES};
    props11.pNext = &driver;
    VkPhysicalDeviceProperties2 props{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
    props.pNext = &props11;
    vkGetPhysicalDeviceProperties2(physicalDevice_, &props);
    driverName_ = fmt::format("{} {}", driver.driverName, driver.driverInfo);
    driverId_ = driver.driverID;
    std::memcpy(pipelineCacheUuid_, props.properties.pipelineCacheUUID, VK_UUID_SIZE);
    vendorId_ = props.properties.vendorID;
    deviceId_ = props.properties.deviceID;

    const VkPhysicalDeviceLimits& l = props.properties.limits;
    limits_.maxStorageBufferRange = l.maxStorageBufferRange;
    limits_.minStorageBufferOffsetAlignment = l.minStorageBufferOffsetAlignment;
    std::copy(std::begin(l.maxComputeWorkGroupCount), std::end(l.maxComputeWorkGroupCount),
              limits_.maxComputeWorkGroupCount);
    limits_.maxComputeWorkGroupInvocations = l.maxComputeWorkGroupInvocations;
    limits_.maxComputeSharedMemorySize = l.maxComputeSharedMemorySize;
    limits_.maxPushConstantsSize = l.maxPushConstantsSize;
    limits_.maxTexelBufferElements = l.maxTexelBufferElements;
    limits_.minTexelBufferOffsetAlignment = l.minTexelBufferOffsetAlignment;
    limits_.subgroupSize = props11.subgroupSize;
    features_.subgroupArithmetic = (props11.subgroupSupportedStages & VK_SHADER_STAGE_COMPUTE_BIT) &&
                                   (props11.subgroupSupportedOperations & VK_SUBGROUP_FEATURE_ARITHMETIC_BIT);
    limits_.timestampPeriodNs = l.timestampPeriod;
    limits_.deviceLocalHeapBytes = info_.deviceLocalBytes;
    memoryBudget_ = memoryBudgetBytes ? memoryBudgetBytes : info_.deviceLocalBytes;
    timestampComputeAndGraphics_ = l.timestampComputeAndGraphics;
}

Result<void> DeviceContext::createDevice(const DeviceOptions& options) {
    readProperties(options.memoryBudgetBytes);
    std::uint32_t familyCount = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(physicalDevice_, &familyCount, nullptr);
    std::vector<VkQueueFamilyProperties> families(familyCount);
    vkGetPhysicalDeviceQueueFamilyProperties(physicalDevice_, &familyCount, families.data());
    for (std::uint32_t i = 0; i < familyCount; ++i) {
        if ((families[i].queueFlags & kGraphicsCompute) == kGraphicsCompute) {
            queueFamily_ = i;
            break;
        }
    }
    features_.timestamps = timestampComputeAndGraphics_ && families[queueFamily_].timestampValidBits > 0;

    // Optional features: only what some shader uses. fp16 arithmetic is the roofline's fp16 kernel's (network
    // kernels unpack fp16 and int8 weights from 32-bit words, which needs no feature).
    VkPhysicalDeviceVulkan12Features have12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
    VkPhysicalDeviceFeatures2 have{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
    have.pNext = &have12;
    vkGetPhysicalDeviceFeatures2(physicalDevice_, &have);

    VkPhysicalDeviceVulkan12Features use12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
    VkPhysicalDeviceFeatures2 use{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
    use.pNext = &use12;
    use12.shaderFloat16 = options.enableFp16 && have12.shaderFloat16;
    features_.fp16Arithmetic = use12.shaderFloat16;

    std::uint32_t extCount = 0;
    vkEnumerateDeviceExtensionProperties(physicalDevice_, nullptr, &extCount, nullptr);
    std::vector<VkExtensionProperties> available(extCount);
    vkEnumerateDeviceExtensionProperties(physicalDevice_, nullptr, &extCount, available.data());
    std::vector<const char*> extensions;
    if (hasExtension(available, "VK_KHR_portability_subset")) {
        extensions.push_back("VK_KHR_portability_subset");
    }
    for (const std::string& name : options.deviceExtensions) {
        if (!hasExtension(available, name.c_str())) {
            return makeError(fmt::format("the device '{}' lacks the extension {}; pick another device with --device",
                                         info_.name, name),
                             VK_ERROR_EXTENSION_NOT_PRESENT);
        }
        extensions.push_back(name.c_str());
    }

    enableFp16_ = options.enableFp16;
    requestedBudget_ = options.memoryBudgetBytes;
    // The second queue: another of the chosen family (GPUs have several), else the first of another family that
    // computes; none on a device with one queue (lavapipe), where openSecondPath() makes a second device.
    std::optional<std::uint32_t> spareFamily;
    if (options.secondQueue) {
        if (families[queueFamily_].queueCount > 1) {
            spareFamily = queueFamily_;
        } else {
            for (std::uint32_t i = 0; i < familyCount && !spareFamily; ++i) {
                if (i != queueFamily_ && (families[i].queueFlags & VK_QUEUE_COMPUTE_BIT) && families[i].queueCount) {
                    spareFamily = i;
                }
            }
        }
    }
    const float priorities[2] = {1.0f, 1.0f};
    VkDeviceQueueCreateInfo queueInfos[2] = {{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO},
                                             {VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO}};
    queueInfos[0].queueFamilyIndex = queueFamily_;
    queueInfos[0].queueCount = spareFamily == queueFamily_ ? 2 : 1;
    queueInfos[0].pQueuePriorities = priorities;
    std::uint32_t queueInfoCount = 1;
    if (spareFamily && *spareFamily != queueFamily_) {
        queueInfos[1].queueFamilyIndex = *spareFamily;
        queueInfos[1].queueCount = 1;
        queueInfos[1].pQueuePriorities = priorities;
        queueInfoCount = 2;
    }

    VkDeviceCreateInfo info{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
    info.pNext = &use;
    info.queueCreateInfoCount = queueInfoCount;
    info.pQueueCreateInfos = queueInfos;
    info.enabledExtensionCount = static_cast<std::uint32_t>(extensions.size());
    info.ppEnabledExtensionNames = extensions.data();
    VkDevice device = VK_NULL_HANDLE;
    VK_TRY(vkCreateDevice(physicalDevice_, &info, nullptr, &device), "creating the Vulkan device");
    device_ = UniqueDevice(device);
    deviceHandle_ = device;
    vkGetDeviceQueue(device, queueFamily_, 0, &queue_);
    if (spareFamily) {
        spareQueueFamily_ = *spareFamily;
        vkGetDeviceQueue(device, spareQueueFamily_, spareQueueFamily_ == queueFamily_ ? 1 : 0, &spareQueue_);
        setName(spareQueue_, VK_OBJECT_TYPE_QUEUE, "vkface second queue");
    }

    setName(deviceHandle_, VK_OBJECT_TYPE_DEVICE, secondPath_ ? "vkface second device" : "vkface device");
    setName(queue_, VK_OBJECT_TYPE_QUEUE, "vkface queue (compute + graphics)");
    return createOwnObjects();
}

Result<void> DeviceContext::createOwnObjects() {
    VkCommandPoolCreateInfo poolInfo{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    poolInfo.flags = VK_COMMAND_POOL_CREATE_TRANSIENT_BIT | VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    poolInfo.queueFamilyIndex = queueFamily_;
    VkCommandPool pool = VK_NULL_HANDLE;
    VK_TRY(vkCreateCommandPool(deviceHandle_, &poolInfo, nullptr, &pool), "creating a command pool");
    commandPool_ = UniqueCommandPool(deviceHandle_, pool);
    setName(pool, VK_OBJECT_TYPE_COMMAND_POOL, "one-time submissions");

    VkFenceCreateInfo fenceInfo{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    VkFence fence = VK_NULL_HANDLE;
    VK_TRY(vkCreateFence(deviceHandle_, &fenceInfo, nullptr, &fence), "creating a fence");
    fence_ = UniqueFence(deviceHandle_, fence);
    setName(fence, VK_OBJECT_TYPE_FENCE, "one-time submissions");
    return {};
}

DeviceContext::~DeviceContext() {
    VKFACE_CHECK(openSecondPaths_.load() == 0); // a second path outlived the context it runs beside
    if (parent_) {
        parent_->openSecondPaths_.fetch_sub(1);
    }
    if (deviceHandle_) {
        if (device_) {
            vkDeviceWaitIdle(deviceHandle_);
        } else {
            // Not vkDeviceWaitIdle: that would need every queue of the application's device locked.
            std::lock_guard lock(*queueLock_);
            vkQueueWaitIdle(queue_);
        }
        if (Result<void> saved = savePipelineCache(); !saved) {
            std::fprintf(stderr, "vkface: warning: %s\n", saved.error().message.c_str());
        }
    }
}

std::string DeviceContext::describe() const {
    return fmt::format("{}, {}, Vulkan {}.{}.{}, {}", info_.name, physicalDeviceTypeName(info_.type),
                       VK_API_VERSION_MAJOR(info_.apiVersion), VK_API_VERSION_MINOR(info_.apiVersion),
                       VK_API_VERSION_PATCH(info_.apiVersion), driverName_);
}

void DeviceContext::setName(VkObjectType type, std::uint64_t handle, std::string_view name) const {
    if (!features_.debugUtils || !vkSetDebugUtilsObjectNameEXT || handle == 0) {
        return;
    }
    const std::string text(name);
    VkDebugUtilsObjectNameInfoEXT info{VK_STRUCTURE_TYPE_DEBUG_UTILS_OBJECT_NAME_INFO_EXT};
    info.objectType = type;
    info.objectHandle = handle;
    info.pObjectName = text.c_str();
    vkSetDebugUtilsObjectNameEXT(deviceHandle_, &info);
}

Result<void> DeviceContext::queueSubmit(const VkSubmitInfo& submit, VkFence fence, std::string_view what) {
    std::lock_guard lock(*queueLock_);
    VK_TRY(vkQueueSubmit(queue_, 1, &submit, fence), fmt::format("submitting {}", what));
    return {};
}

VkResult DeviceContext::queuePresent(const VkPresentInfoKHR& present) {
    std::lock_guard lock(*queueLock_);
    return vkQueuePresentKHR(queue_, &present);
}

Result<void> DeviceContext::waitFence(VkFence fence, std::string_view what) {
    VkResult r = vkWaitForFences(deviceHandle_, 1, &fence, VK_TRUE, kFenceTimeoutNs);
    if (r == VK_TIMEOUT) {
        return makeError(
            fmt::format("{} did not finish within {} s; the device may be hung", what, kFenceTimeoutNs / 1000000000ull),
            VK_TIMEOUT);
    }
    VK_TRY(r, fmt::format("waiting for {}", what));
    return {};
}

Result<void> DeviceContext::submitAndWait(const std::function<void(VkCommandBuffer)>& record, std::string_view what) {
    VkCommandBufferAllocateInfo alloc{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    alloc.commandPool = commandPool_.get();
    alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    alloc.commandBufferCount = 1;
    VkCommandBuffer cmd = VK_NULL_HANDLE;
    VK_TRY(vkAllocateCommandBuffers(deviceHandle_, &alloc, &cmd), "allocating a command buffer");
    struct FreeOnExit {
        VkDevice device;
        VkCommandPool pool;
        VkCommandBuffer cmd;
        ~FreeOnExit() { vkFreeCommandBuffers(device, pool, 1, &cmd); }
    } freeOnExit{deviceHandle_, commandPool_.get(), cmd};

    VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    VK_TRY(vkBeginCommandBuffer(cmd, &begin), "beginning a command buffer");
    record(cmd);
    VK_TRY(vkEndCommandBuffer(cmd), fmt::format("recording {}", what));

    VkFence fence = fence_.get();
    VK_TRY(vkResetFences(deviceHandle_, 1, &fence), "resetting a fence");
    VkSubmitInfo submit{VK_STRUCTURE_TYPE_SUBMIT_INFO};
    submit.commandBufferCount = 1;
    submit.pCommandBuffers = &cmd;
    VKFACE_TRY(queueSubmit(submit, fence, what));
    return waitFence(fence, what);
}

Result<void> DeviceContext::reserveMemory(std::uint64_t bytes, std::string_view what) {
    if (secondPath_ == SecondPath::Queue) {
        return parent_->reserveMemory(bytes, what); // one device, one budget
    }
    std::uint64_t current = memoryCurrent_.load();
    do {
        if (current + bytes > memoryBudget_) {
            return makeError(fmt::format("allocating {} ({:.1f} MiB) would exceed the device memory budget "
                                         "({:.1f} MiB in use of {:.1f} MiB) (the device has run out of memory; "
                                         "use a smaller network configuration or --precision fp16, or pick "
                                         "another device with --device)",
                                         what, bytes / 1048576.0, current / 1048576.0, memoryBudget_ / 1048576.0),
                             VK_ERROR_OUT_OF_DEVICE_MEMORY);
        }
    } while (!memoryCurrent_.compare_exchange_weak(current, current + bytes));
    memoryAllocations_.fetch_add(1);
    std::uint64_t peak = memoryPeak_.load();
    while (current + bytes > peak && !memoryPeak_.compare_exchange_weak(peak, current + bytes)) {
    }
    return {};
}

void DeviceContext::releaseMemory(std::uint64_t bytes) {
    if (secondPath_ == SecondPath::Queue) {
        parent_->releaseMemory(bytes);
        return;
    }
    VKFACE_CHECK(memoryCurrent_.load() >= bytes);
    memoryCurrent_.fetch_sub(bytes);
    memoryAllocations_.fetch_sub(1);
}

MemoryStats DeviceContext::memoryStats() const {
    if (secondPath_ == SecondPath::Queue) {
        return parent_->memoryStats();
    }
    return MemoryStats{memoryCurrent_.load(), memoryPeak_.load(), memoryAllocations_.load()};
}

} // namespace vkface
