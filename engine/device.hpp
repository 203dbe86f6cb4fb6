// DeviceContext: the one Vulkan instance, physical device, device, queue and pipeline cache of a process.
// The application creates it (create()), or makes it from the Vulkan objects it already has (adopt()), and
// lends it by reference to the engine and the renderer; neither owns it and there is no global device. It
// outlives every object created from it.
//
// Thread safety: the queue is shared by compute and graphics; submissions go through queueSubmit(), which
// serialises them (with an adopted device, under the application's queue mutex when it gave one).
// submitAndWait() uses one internal command pool and is for one thread at a time.
//
// A second submission path (openSecondPath()): work that must not wait behind this queue's submissions (the
// live pipeline's eye network beside the avatar's render) gets a context of its own on the same physical
// device: a second queue of this device where it has one (DeviceOptions::secondQueue), else a second VkDevice
// (lavapipe has one queue, and executes each device's queue on a thread of its own). Either way the two
// contexts share no buffers or pipelines: what is made through one is used only through it, and results cross
// through host memory.
#pragma once

#include "core/result.hpp"
#include "engine/device_select.hpp"
#include "engine/handle.hpp"

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace vkface {

enum class Validation {
    Off,
    On,              // Khronos validation layer, core checks
    Synchronization, // core checks plus synchronization validation
};

struct ValidationMessage {
    VkDebugUtilsMessageSeverityFlagBitsEXT severity;
    std::string text;
};

struct DeviceOptions {
    std::string applicationName = "vkface";
    // --device: an index or part of a name. Empty: VKFACE_DEVICE, else the best device (device_select.hpp).
    std::string deviceSelector;
    // Off here can be raised by VKFACE_VALIDATION=1 (or =sync) in the environment.
    Validation validation = Validation::Off;
    // Enables 16-bit storage (fp16 weights) when the device has it.
    bool enableFp16 = true;
    // The Vulkan loader library. Empty: VKFACE_VULKAN_LOADER, else the system's libvulkan.so.1.
    std::string loaderPath;
    // Where the pipeline cache persists. Empty: VKFACE_CACHE_DIR, $XDG_CACHE_HOME/vkface or ~/.cache/vkface.
    // "none" keeps it in memory only.
    std::filesystem::path pipelineCacheDir;
    // Device memory the context may allocate in all; 0 means the size of the device-local heap.
    std::uint64_t memoryBudgetBytes = 0;
    // Extra extensions, e.g. surface and swapchain for a window.
    std::vector<std::string> instanceExtensions;
    std::vector<std::string> deviceExtensions;
    // Receives each validation warning and error; the default prints it to stderr.
    std::function<void(const ValidationMessage&)> onValidationMessage;
    // Also creates a second queue, for openSecondPath(), when the device has one that can compute: a second
    // queue of the chosen family, or the first of another family with compute.
    bool secondQueue = false;
};

// How a context made by DeviceContext::openSecondPath() reaches the physical device.
enum class SecondPath {
    Queue,  // a second queue of the first context's VkDevice
    Device, // a VkDevice of its own on the same physical device
};

// An application's own Vulkan objects, for DeviceContext::adopt. vkface destroys none of them (it destroys only
// what it creates on the device: its command pool, fence, pipeline cache, buffers and pipelines), and they must
// outlive the context. Vulkan cannot be asked what was enabled on a device, so the application says it.
struct AdoptedDevice {
    VkInstance instance = VK_NULL_HANDLE;
    VkPhysicalDevice physicalDevice = VK_NULL_HANDLE;
    VkDevice device = VK_NULL_HANDLE;
    std::uint32_t queueFamily = 0; // a family with compute
    std::uint32_t queueIndex = 0;
    std::uint32_t apiVersion = 0; // the instance's VkApplicationInfo::apiVersion; vkface needs 1.2
    // The VkPhysicalDeviceFeatures2 chain given to vkCreateDevice (its pNext), and the enabled extensions.
    const VkPhysicalDeviceFeatures2* enabledFeatures = nullptr;
    std::vector<std::string> instanceExtensions;
    std::vector<std::string> deviceExtensions;
    // The loader entry point the application uses (e.g. from OpenXR); null: the system's libvulkan.so.1.
    PFN_vkGetInstanceProcAddr getInstanceProcAddr = nullptr;
    // Locked around each vkface use of the queue. Null: the application promises not to use the queue (nor
    // vkDeviceWaitIdle) while a vkface call runs, e.g. by calling vkface from its render thread.
    std::mutex* queueMutex = nullptr;
    std::filesystem::path pipelineCacheDir; // as DeviceOptions::pipelineCacheDir
    std::uint64_t memoryBudgetBytes = 0;    // as DeviceOptions::memoryBudgetBytes
};

struct DeviceFeatures {
    bool fp16Arithmetic = false; // shaderFloat16 enabled
    bool timestamps = false;     // timestamps valid on the compute/graphics queue
    bool debugUtils = false;
    bool subgroupArithmetic = false; // subgroupAdd and friends in compute shaders
};

struct DeviceLimits {
    std::uint64_t maxStorageBufferRange = 0;
    std::uint64_t minStorageBufferOffsetAlignment = 0;
    std::uint32_t maxComputeWorkGroupCount[3] = {};
    std::uint32_t maxComputeWorkGroupInvocations = 0;
    std::uint32_t maxComputeSharedMemorySize = 0;
    std::uint32_t maxPushConstantsSize = 0;
    std::uint64_t maxTexelBufferElements = 0;
    std::uint64_t minTexelBufferOffsetAlignment = 0;
    std::uint32_t subgroupSize = 0;
    double timestampPeriodNs = 0;
    std::uint64_t deviceLocalHeapBytes = 0;
};

struct MemoryStats {
    std::uint64_t currentBytes = 0;
    std::uint64_t peakBytes = 0;
    std::uint64_t allocations = 0;
};

class DeviceContext {
public:
    static Result<std::unique_ptr<DeviceContext>> create(const DeviceOptions& options = {});
    // Works on the application's device (device_adopt.cpp). Refused, naming each missing item, when the
    // Vulkan version, a required feature or a required extension is not there: requiredAdoptedFeatures().
    static Result<std::unique_ptr<DeviceContext>> adopt(const AdoptedDevice& adopted);
    // The device features an adopted device must have enabled, by their Vulkan names.
    static std::vector<std::string> requiredAdoptedFeatures();
    // A second submission path onto this context's physical device (engine/device_second_path.cpp): on the
    // second queue when this context has one, else on a second VkDevice. It shares this context's instance
    // (its validation messages come to this context's callback) and must be destroyed before this context.
    // Refused for an adopted device (the application owns its queues) and for a second path itself.
    Result<std::unique_ptr<DeviceContext>> openSecondPath();
    // Set on a context made by openSecondPath().
    std::optional<SecondPath> secondPath() const { return secondPath_; }
    // Whether openSecondPath() would give a second queue of this device (rather than a second device).
    bool hasSecondQueue() const { return spareQueue_ != VK_NULL_HANDLE; }

    DeviceContext(const DeviceContext&) = delete;
    DeviceContext& operator=(const DeviceContext&) = delete;
    ~DeviceContext();

    VkInstance instance() const { return instanceHandle_; }
    VkPhysicalDevice physicalDevice() const { return physicalDevice_; }
    VkDevice device() const { return deviceHandle_; }
    bool adopted() const { return !device_ && deviceHandle_ != VK_NULL_HANDLE && !secondPath_; }
    VkQueue queue() const { return queue_; }
    std::uint32_t queueFamily() const { return queueFamily_; }
    VkPipelineCache pipelineCache() const { return pipelineCache_ ? pipelineCache_.get() : borrowedPipelineCache_; }

    const PhysicalDeviceInfo& info() const { return info_; }
    const DeviceFeatures& features() const { return features_; }
    const DeviceLimits& limits() const { return limits_; }
    Validation validation() const { return validation_; }
    VkDriverId driverId() const { return driverId_; } // VK_DRIVER_ID_MESA_LLVMPIPE for lavapipe
    // "llvmpipe (LLVM 15.0.6, 256 bits), CPU, Vulkan 1.3, Mesa 22.3.6"
    std::string describe() const;
    // A file-name-safe key for per-device caches (pipeline cache, roofline).
    std::string cacheKey() const;
    std::filesystem::path cacheDir() const { return cacheDir_; }

    // Serialised vkQueueSubmit on the shared queue.
    Result<void> queueSubmit(const VkSubmitInfo& submit, VkFence fence, std::string_view what);
    // Serialised vkQueuePresentKHR on the same queue. Returns the VkResult, since VK_SUBOPTIMAL_KHR and
    // VK_ERROR_OUT_OF_DATE_KHR are a window's normal life (resize), not errors to report.
    VkResult queuePresent(const VkPresentInfoKHR& present);
    // Records with `record` into a one-time command buffer, submits it and waits for it to finish.
    Result<void> submitAndWait(const std::function<void(VkCommandBuffer)>& record, std::string_view what);
    // Waits for a fence, turning a lost device or a hang into an Error.
    Result<void> waitFence(VkFence fence, std::string_view what);

    void setName(VkObjectType type, std::uint64_t handle, std::string_view name) const;
    template <class Handle>
    void setName(Handle handle, VkObjectType type, std::string_view name) const {
        setName(type, reinterpret_cast<std::uint64_t>(handle), name);
    }

    // Device-memory accounting against the budget (memory.cpp allocates through these); a second queue's is its
    // device's.
    Result<void> reserveMemory(std::uint64_t bytes, std::string_view what);
    void releaseMemory(std::uint64_t bytes);
    MemoryStats memoryStats() const;
    std::uint64_t memoryBudget() const { return memoryBudget_; }

    // For a second path, its first context's count: both devices' messages arrive through its messenger.
    std::uint64_t validationMessageCount() const {
        return parent_ ? parent_->validationMessageCount() : validationMessages_.load();
    }

    // Writes the pipeline cache to disk (also done on destruction). Disk errors are reported, not fatal.
    Result<void> savePipelineCache();

private:
    DeviceContext() = default;
    Result<void> createInstance(const DeviceOptions& options);
    Result<void> choosePhysicalDevice(const DeviceOptions& options);
    Result<void> createDevice(const DeviceOptions& options);
    // What both create() and adopt() read of the physical device, and the objects vkface owns on the device.
    void readProperties(std::uint64_t memoryBudgetBytes);
    Result<void> createOwnObjects();
    Result<void> createPipelineCache(); // from cacheDir_ (engine/device_pipeline_cache.cpp)
    // DeviceOptions::pipelineCacheDir, else VKFACE_CACHE_DIR, else the user's cache folder.
    static std::filesystem::path resolveCacheDir(const std::filesystem::path& requested);
    static VKAPI_ATTR VkBool32 VKAPI_CALL onDebugMessage(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                         VkDebugUtilsMessageTypeFlagsEXT types,
                                                         const VkDebugUtilsMessengerCallbackDataEXT* data, void* self);

    std::function<void(const ValidationMessage&)> onValidationMessage_;
    std::atomic<std::uint64_t> validationMessages_{0};
    Validation validation_ = Validation::Off;

    // Owners are destroyed in reverse order of declaration: the device's objects (below), the device, the
    // messenger, the instance. An adopted context leaves instance_, messenger_ and device_ empty.
    VkInstance instanceHandle_ = VK_NULL_HANDLE;
    VkDevice deviceHandle_ = VK_NULL_HANDLE;
    UniqueInstance instance_;
    UniqueDebugMessenger messenger_;
    VkPhysicalDevice physicalDevice_ = VK_NULL_HANDLE;
    UniqueDevice device_;
    VkQueue queue_ = VK_NULL_HANDLE;
    std::uint32_t queueFamily_ = 0;
    // DeviceOptions::secondQueue's queue, given to the second path, and how the device was asked for.
    VkQueue spareQueue_ = VK_NULL_HANDLE;
    std::uint32_t spareQueueFamily_ = 0;
    bool enableFp16_ = true;
    std::uint64_t requestedBudget_ = 0;
    // A second path's first context (which outlives it), and how many second paths a first context has open.
    DeviceContext* parent_ = nullptr;
    std::optional<SecondPath> secondPath_;
    std::atomic<int> openSecondPaths_{0};
    std::string cacheFileTag_; // a second device's pipeline cache file is its own
    PhysicalDeviceInfo info_;
    std::string driverName_;
    VkDriverId driverId_ = VkDriverId(0);
    bool timestampComputeAndGraphics_ = false;
    std::uint8_t pipelineCacheUuid_[VK_UUID_SIZE] = {};
    std::uint32_t vendorId_ = 0;
    std::uint32_t deviceId_ = 0;
    DeviceFeatures features_;
    DeviceLimits limits_;

    std::filesystem::path cacheDir_;
    std::filesystem::path pipelineCachePath_;

    std::mutex queueMutex_;
    std::mutex* queueLock_ = &queueMutex_; // the application's, for an adopted device that has one
    std::uint64_t memoryBudget_ = 0;
    std::atomic<std::uint64_t> memoryCurrent_{0};
    std::atomic<std::uint64_t> memoryPeak_{0};
    std::atomic<std::uint64_t> memoryAllocations_{0};

    // Destroyed before the device, in reverse order of declaration. A second queue uses its device's cache.
    VkPipelineCache borrowedPipelineCache_ = VK_NULL_HANDLE;
    UniquePipelineCache pipelineCache_;
    UniqueCommandPool commandPool_;
    UniqueFence fence_;
};

} // namespace vkface
