// vkface as a library: the face tracker of a VR application, running on the application's own Vulkan device
// (the one OpenXR's XR_KHR_vulkan_enable2 gave it), so that tracking and rendering share one device and the
// weights reach the renderer without a trip through the host.
//
//   auto device = vkface::Device::adopt({.instance = ..., .physicalDevice = ..., .device = ..., ...});
//   auto tracker = vkface::FaceTracker::create(**device, {.models = {.folder = "models"}});
//   (*tracker)->setFrames(mouthPixels, eyePixels);
//   (*tracker)->step({.wait = {renderDone, n}, .signal = {weightsReady, n}});
//   (*tracker)->weightsBuffer(); // 57 floats on the device, in shapeNames() order; or readWeights()
//
// Ownership: vkface destroys none of the application's Vulkan objects. It creates, on the application's
// device, its own command pool, fence, pipeline cache, buffers and pipelines, and destroys them with the
// Device and FaceTracker objects; destroy every FaceTracker before its Device, and the Device before the
// application destroys its VkDevice. After that the application's device is as it was.
//
// Synchronisation with the application's work:
//   - Queue access: Vulkan requires vkQueueSubmit on one queue to be externally synchronised. vkface submits to
//     the queue the application named, from the thread that calls step() or create(), holding
//     VulkanObjects::queueMutex when one is given. Without one the application promises that it does not use
//     that queue (nor vkDeviceWaitIdle) while a vkface call runs, e.g. by calling vkface from its render thread.
//   - Work on the device: step() is synchronous. It first waits, on the host, until StepSync::wait (a timeline
//     semaphore of the application's) reaches its value, so the frame may come from the application's work;
//     then it runs the frame on the queue and waits for vkface's own fence; then it signals StepSync::signal
//     to its value from the host. The application's submission that waits on that value sees the weights
//     (a semaphore wait makes the device's writes visible to the stages in its wait mask). Without semaphores,
//     work the application submits to the same queue after step() returns may read the weights buffer after
//     a pipeline barrier from VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT (VK_ACCESS_SHADER_WRITE_BIT).
//   - The weights buffer is rewritten by each step(): the application's reads of one frame's weights must
//     finish before its next call of step() (wait for them, e.g. through StepSync::wait).
//   - A Device and its FaceTrackers are for one thread at a time.
//
// Errors: what can fail for reasons outside the program (no device feature, a bad model file, out of memory)
// returns a Status or an Expected<T> whose message says what to do. Nothing here throws.
#pragma once

#include <vulkan/vulkan_core.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace vkface {

class Buffer;        // internal
class DeviceContext; // internal
namespace face {
class FaceModel; // internal
}

// "0.1.0": the version of the library, as `vkface --version` and the CMake and pkg-config packages say it.
const char* version();

// Success, or a failure with a message a user can act on and the VkResult behind it (0 when none).
class Status {
public:
    Status() = default;
    explicit Status(std::string message, std::int32_t vkResult = 0)
        : message_(std::move(message))
        , vkResult_(vkResult)
        , failed_(true) {}

    bool ok() const { return !failed_; }
    explicit operator bool() const { return ok(); }
    const std::string& message() const { return message_; }
    std::int32_t vkResult() const { return vkResult_; }

private:
    std::string message_;
    std::int32_t vkResult_ = 0;
    bool failed_ = false;
};

// A value, or the Status of why there is none. value() on a failure prints the message and aborts.
template <class T>
class [[nodiscard]] Expected {
public:
    Expected(T value)
        : state_(std::in_place_index<0>, std::move(value)) {}
    Expected(Status failure)
        : state_(std::in_place_index<1>, std::move(failure)) {}

    bool ok() const { return state_.index() == 0; }
    explicit operator bool() const { return ok(); }
    T& value() & { return checked(), std::get<0>(state_); }
    const T& value() const& { return checked(), std::get<0>(state_); }
    T&& value() && { return checked(), std::get<0>(std::move(state_)); }
    T& operator*() & { return value(); }
    const T& operator*() const& { return value(); }
    T* operator->() { return &value(); }
    const T* operator->() const { return &value(); }
    // The failure; a default (ok) Status when there is a value.
    Status status() const { return ok() ? Status() : std::get<1>(state_); }

private:
    void checked() const {
        if (!ok()) {
            std::fprintf(stderr, "vkface: value() of a failed result: %s\n", std::get<1>(state_).message().c_str());
            std::abort();
        }
    }
    std::variant<T, Status> state_;
};

// The application's Vulkan objects that vkface works on. Vulkan cannot be asked what was enabled on a device,
// so the application says it: the VkPhysicalDeviceFeatures2 chain it gave vkCreateDevice and the extensions.
// Required (Device::requiredFeatures()): an instance and a device of Vulkan 1.2 or later, a queue with
// compute, the feature timelineSemaphore, and VK_KHR_portability_subset where the device has it.
struct VulkanObjects {
    VkInstance instance = VK_NULL_HANDLE;
    VkPhysicalDevice physicalDevice = VK_NULL_HANDLE;
    VkDevice device = VK_NULL_HANDLE;
    std::uint32_t queueFamily = 0;
    std::uint32_t queueIndex = 0;
    std::uint32_t apiVersion = 0; // the instance's VkApplicationInfo::apiVersion
    const VkPhysicalDeviceFeatures2* enabledFeatures = nullptr;
    std::vector<std::string> instanceExtensions; // enabled; VK_EXT_debug_utils lets vkface name its objects
    std::vector<std::string> deviceExtensions;
    // The loader entry point the application uses; null: the system's libvulkan.so.1.
    PFN_vkGetInstanceProcAddr getInstanceProcAddr = nullptr;
    std::mutex* queueMutex = nullptr; // see "Queue access" above
    // Where vkface keeps its pipeline cache between runs. Empty: VKFACE_CACHE_DIR, else ~/.cache/vkface;
    // "none": in memory only.
    std::filesystem::path pipelineCacheDir;
};

class Device {
public:
    // Checks everything vkface needs first; a refusal names each missing item and creates nothing.
    static Expected<std::unique_ptr<Device>> adopt(const VulkanObjects& objects);
    // The device features an adopted device must have enabled, by their Vulkan names.
    static std::vector<std::string> requiredFeatures();

    Device(const Device&) = delete;
    Device& operator=(const Device&) = delete;
    ~Device();

    // "llvmpipe (LLVM 15.0.6, 256 bits), CPU, Vulkan 1.3, Mesa 22.3.6"
    std::string describe() const;

private:
    explicit Device(std::unique_ptr<DeviceContext> context);
    friend class FaceTracker;
    std::unique_ptr<DeviceContext> context_;
};

// The face networks: a folder with mouth.onnx, neutral.onnx and eye.onnx (as `vkface model init` and training
// write them), or, with an empty folder, networks of the paper's shape with random weights from a seed, which
// run at the real cost but whose output means nothing.
struct Models {
    std::filesystem::path folder;
    std::string randomConfig = "paper"; // "paper" or "small"
    std::uint32_t seed = 1;
};

enum class PixelFormat { Gray8, Rgb8, Bgr8, Rgba8, Bgra8 };

// One camera's frames as setFrames() receives them: rows of width pixels, rowBytes apart (0: packed).
struct CameraFormat {
    PixelFormat format = PixelFormat::Rgb8;
    std::uint32_t width = 0, height = 0;
    std::uint32_t rowBytes = 0;
};

enum class WeightPrecision { Fp32, Fp16, Int8 }; // how the networks' weights are stored on the device

struct TrackerOptions {
    Models models;
    CameraFormat mouth{PixelFormat::Rgb8, 640, 480, 0}; // the paper's mouth camera
    CameraFormat eye{PixelFormat::Gray8, 320, 240, 0};  // and its infrared eye camera
    WeightPrecision precision = WeightPrecision::Fp32;
    // The neutral gate of the paper's Eq. 6, sigmoid(alpha (psi_N + beta)) * psi_E.
    float gateAlpha = 1.0f;
    float gateBeta = 0.0f;
};

// A point on one of the application's timeline semaphores. A null semaphore: no wait, or no signal.
struct TimelinePoint {
    VkSemaphore semaphore = VK_NULL_HANDLE;
    std::uint64_t value = 0;
};

struct StepSync {
    TimelinePoint wait;   // waited for on the host before the frame runs
    TimelinePoint signal; // signalled from the host once its weights are written
};

// Part of a VkBuffer: the weights, as 32-bit floats.
struct BufferRange {
    VkBuffer buffer = VK_NULL_HANDLE;
    VkDeviceSize offset = 0; // bytes
    VkDeviceSize size = 0;   // bytes
};

// The names of one weight slot: the rig's own, ARKit's (a shape that drives a left/right pair lists both) and
// VRCFaceTracking's Unified Expressions. Empty strings where there is no counterpart.
struct ShapeName {
    std::string_view name;
    std::array<std::string_view, 2> arkit;
    std::array<std::string_view, 4> unified;
};

class FaceTracker {
public:
    static Expected<std::unique_ptr<FaceTracker>> create(Device& device, const TrackerOptions& options);

    FaceTracker(const FaceTracker&) = delete;
    FaceTracker& operator=(const FaceTracker&) = delete;
    ~FaceTracker();

    // Copies one frame of each camera, laid out as TrackerOptions said, for the next step().
    Status setFrames(std::span<const std::uint8_t> mouth, std::span<const std::uint8_t> eye);
    // The same from frames in the application's buffers (VK_BUFFER_USAGE_TRANSFER_SRC_BIT), written by its
    // work on the same queue or from the host: vkface waits on the host until `ready` is reached, then copies
    // them on the queue, after a barrier from all earlier commands' writes. They travel through host memory
    // (a copy down and one up) until the face model takes frames on the device.
    Status setFrames(const BufferRange& mouth, const BufferRange& eye, const TimelinePoint& ready = {});
    // Runs the networks on the frames of the last setFrames() (see "Synchronisation" above).
    Status step(const StepSync& sync = {});

    // The latest frame's weights, in slot order: the gated networks' outputs, not clamped (a trained model's lie
    // in [0, 1]; random weights give any value).
    Expected<std::vector<float>> readWeights() const;
    // The same weights on the device, for the application's renderer to read (as a storage or uniform texel
    // buffer, or a copy source). The range stays the same for the tracker's life.
    BufferRange weightsBuffer() const;
    static constexpr std::size_t kWeightCount = 57;
    static std::span<const ShapeName> shapeNames(); // kWeightCount of them, in slot order

    // Which models are in use ("trained models from models/", or a warning that the weights are random).
    const std::string& modelDescription() const { return modelDescription_; }
    std::uint64_t framesRun() const;

private:
    FaceTracker() = default;
    Device* device_ = nullptr;
    std::unique_ptr<face::FaceModel> model_;
    std::unique_ptr<Buffer> frameStaging_; // for frames from the application's buffers
    std::string modelDescription_;
};

} // namespace vkface
