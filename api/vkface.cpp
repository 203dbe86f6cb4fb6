// The public API (include/vkface/vkface.hpp) over the engine's DeviceContext and the face model. What it adds
// is the contract with an application: an adopted device, its timeline semaphores around each frame, and the
// weights' names and buffer. Internal errors become a Status at this boundary.
#include "vkface/vkface.hpp"

#include "engine/device.hpp"
#include "engine/memory.hpp"
#include "engine/onnx.hpp"
#include "face/face_model.hpp"
#include "rig/rig.hpp"

#include <fmt/format.h>

namespace vkface {

namespace {

constexpr std::uint64_t kSemaphoreTimeoutNs = 10ull * 1000 * 1000 * 1000;

Status toStatus(const Error& e) {
    return Status(e.message, e.vkResult);
}
Status toStatus(const Result<void>& r) {
    return r ? Status() : toStatus(r.error());
}

// Waits on the host for the application's timeline value; a null semaphore is no wait.
Status waitFor(VkDevice device, const TimelinePoint& point, const char* what) {
    if (!point.semaphore) {
        return {};
    }
    VkSemaphoreWaitInfo wait{VK_STRUCTURE_TYPE_SEMAPHORE_WAIT_INFO};
    wait.semaphoreCount = 1;
    wait.pSemaphores = &point.semaphore;
    wait.pValues = &point.value;
    const VkResult r = vkWaitSemaphores(device, &wait, kSemaphoreTimeoutNs);
    if (r == VK_TIMEOUT) {
        return Status(fmt::format("the application's timeline semaphore did not reach {} within {} s ({}); is the "
                                  "work that signals it submitted?",
                                  point.value, kSemaphoreTimeoutNs / 1000000000ull, what),
                      r);
    }
    return r == VK_SUCCESS ? Status() : toStatus(vkError(r, "waiting for the application's timeline semaphore"));
}

ops::PixelFormat toPixelFormat(PixelFormat f) {
    switch (f) {
    case PixelFormat::Gray8:
        return ops::PixelFormat::Gray8;
    case PixelFormat::Rgb8:
        return ops::PixelFormat::Rgb8;
    case PixelFormat::Bgr8:
        return ops::PixelFormat::Bgr8;
    case PixelFormat::Rgba8:
        return ops::PixelFormat::Rgba8;
    case PixelFormat::Bgra8:
        return ops::PixelFormat::Bgra8;
    }
    return ops::PixelFormat::Rgb8;
}

Precision toPrecision(WeightPrecision p) {
    switch (p) {
    case WeightPrecision::Fp16:
        return Precision::Fp16;
    case WeightPrecision::Int8:
        return Precision::Int8;
    case WeightPrecision::Fp32:
        break;
    }
    return Precision::Fp32;
}

face::CameraInput toCamera(const CameraFormat& c) {
    face::CameraInput input;
    input.layout = ops::FrameLayout{.format = toPixelFormat(c.format),
                                    .width = c.width,
                                    .height = c.height,
                                    .rowBytes = c.rowBytes,
                                    .byteOffset = 0};
    return input;
}

Result<face::FaceNetworks> loadModels(const Models& models, std::string& description) {
    if (models.folder.empty()) {
        VKFACE_ASSIGN(face::NetworkConfig config, face::configByName(models.randomConfig));
        description = fmt::format("RANDOM WEIGHTS ({} configuration, seed {}): no trained model is in use, so the "
                                  "weights it outputs mean nothing",
                                  models.randomConfig, models.seed);
        return face::buildFaceNetworks(config, models.seed);
    }
    face::FaceNetworks n;
    // FaceModel::create checks that each file holds the network its name says.
    using Slot = std::pair<const char*, graph::Graph*>;
    for (auto [file, target] :
         {Slot{"mouth.onnx", &n.mouth}, Slot{"neutral.onnx", &n.neutral}, Slot{"eye.onnx", &n.eye}}) {
        const std::filesystem::path path = models.folder / file;
        std::error_code ec;
        if (!std::filesystem::is_regular_file(path, ec)) {
            return makeError(fmt::format("the model folder {} has no {}; it must hold mouth.onnx, neutral.onnx and "
                                         "eye.onnx (`vkface model init` writes networks of the right shape)",
                                         models.folder.string(), file));
        }
        VKFACE_ASSIGN(*target, loadOnnx(path));
    }
    description = fmt::format("trained models from {}", models.folder.string());
    return n;
}

std::vector<ShapeName> makeShapeNames() {
    std::vector<ShapeName> names;
    for (const rig::Blendshape& s : rig::shapes()) {
        names.push_back(ShapeName{.name = s.name, .arkit = s.arkit, .unified = s.unified});
    }
    return names;
}

} // namespace

static_assert(FaceTracker::kWeightCount == rig::kShapeCount);

const char* version() {
    return VKFACE_VERSION;
}

Device::Device(std::unique_ptr<DeviceContext> context)
    : context_(std::move(context)) {}

Device::~Device() = default;

Expected<std::unique_ptr<Device>> Device::adopt(const VulkanObjects& o) {
    AdoptedDevice a;
    a.instance = o.instance;
    a.physicalDevice = o.physicalDevice;
    a.device = o.device;
    a.queueFamily = o.queueFamily;
    a.queueIndex = o.queueIndex;
    a.apiVersion = o.apiVersion;
    a.enabledFeatures = o.enabledFeatures;
    a.instanceExtensions = o.instanceExtensions;
    a.deviceExtensions = o.deviceExtensions;
    a.getInstanceProcAddr = o.getInstanceProcAddr;
    a.queueMutex = o.queueMutex;
    a.pipelineCacheDir = o.pipelineCacheDir;
    Result<std::unique_ptr<DeviceContext>> context = DeviceContext::adopt(a);
    if (!context) {
        return toStatus(context.error());
    }
    return std::unique_ptr<Device>(new Device(std::move(*context)));
}

std::vector<std::string> Device::requiredFeatures() {
    return DeviceContext::requiredAdoptedFeatures();
}

std::string Device::describe() const {
    return context_->describe();
}

Expected<std::unique_ptr<FaceTracker>> FaceTracker::create(Device& device, const TrackerOptions& options) {
    std::unique_ptr<FaceTracker> tracker(new FaceTracker());
    tracker->device_ = &device;
    Result<face::FaceNetworks> networks = loadModels(options.models, tracker->modelDescription_);
    if (!networks) {
        return toStatus(networks.error());
    }
    face::FaceModelOptions modelOptions;
    modelOptions.precision = toPrecision(options.precision);
    modelOptions.gate = ops::GateControls{.alpha = options.gateAlpha, .beta = options.gateBeta};
    modelOptions.mouth = toCamera(options.mouth);
    modelOptions.eye = toCamera(options.eye);
    Result<std::unique_ptr<face::FaceModel>> model =
        face::FaceModel::create(*device.context_, std::move(*networks), modelOptions);
    if (!model) {
        return toStatus(model.error());
    }
    tracker->model_ = std::move(*model);
    return tracker;
}

FaceTracker::~FaceTracker() = default;

Status FaceTracker::setFrames(std::span<const std::uint8_t> mouth, std::span<const std::uint8_t> eye) {
    return toStatus(model_->setFrames(mouth, eye));
}

Status FaceTracker::setFrames(const BufferRange& mouth, const BufferRange& eye, const TimelinePoint& ready) {
    if (!mouth.buffer || !eye.buffer || mouth.size == 0 || eye.size == 0) {
        return Status("setFrames from buffers needs the application's mouth and eye buffers, each with a size");
    }
    DeviceContext& device = *device_->context_;
    if (Status s = waitFor(device.device(), ready, "the frames' ready point"); !s) {
        return s;
    }
    const VkDeviceSize bytes = mouth.size + eye.size;
    if (!frameStaging_ || frameStaging_->size() < bytes) {
        Result<Buffer> staging = Buffer::create(device, bytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT, MemoryUse::Readback,
                                                "frames from the application's buffers");
        if (!staging) {
            return toStatus(staging.error());
        }
        frameStaging_ = std::make_unique<Buffer>(std::move(*staging));
    }
    const VkBuffer staging = frameStaging_->handle();
    Result<void> copied = device.submitAndWait(
        [&](VkCommandBuffer cmd) {
            // The application's writes: by earlier commands on this queue, or by the host before the submission.
            VkMemoryBarrier in{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
            in.srcAccessMask = VK_ACCESS_MEMORY_WRITE_BIT;
            in.dstAccessMask = VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
            vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 1, &in, 0,
                                 nullptr, 0, nullptr);
            const VkBufferCopy mouthRegion{mouth.offset, 0, mouth.size}, eyeRegion{eye.offset, mouth.size, eye.size};
            vkCmdCopyBuffer(cmd, mouth.buffer, staging, 1, &mouthRegion);
            vkCmdCopyBuffer(cmd, eye.buffer, staging, 1, &eyeRegion);
            VkMemoryBarrier out{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
            out.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
            out.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
            vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &out, 0,
                                 nullptr, 0, nullptr);
        },
        "copying the application's frames");
    if (!copied) {
        return toStatus(copied.error());
    }
    const auto* bytesIn = static_cast<const std::uint8_t*>(frameStaging_->mapped());
    return setFrames(std::span(bytesIn, mouth.size), std::span(bytesIn + mouth.size, eye.size));
}

Status FaceTracker::step(const StepSync& sync) {
    VkDevice device = device_->context_->device();
    if (Status s = waitFor(device, sync.wait, "StepSync::wait"); !s) {
        return s;
    }
    if (Status s = toStatus(model_->step()); !s) {
        return s;
    }
    if (sync.signal.semaphore) {
        VkSemaphoreSignalInfo signal{VK_STRUCTURE_TYPE_SEMAPHORE_SIGNAL_INFO};
        signal.semaphore = sync.signal.semaphore;
        signal.value = sync.signal.value;
        if (VkResult r = vkSignalSemaphore(device, &signal); r != VK_SUCCESS) {
            return toStatus(vkError(r, "signalling the application's timeline semaphore (StepSync::signal; its "
                                       "value must grow with each signal)"));
        }
    }
    return {};
}

Expected<std::vector<float>> FaceTracker::readWeights() const {
    Result<std::vector<float>> weights = model_->readWeights();
    if (!weights) {
        return toStatus(weights.error());
    }
    return std::move(*weights);
}

BufferRange FaceTracker::weightsBuffer() const {
    const TensorView v = model_->weights();
    return BufferRange{.buffer = v.buffer,
                       .offset = VkDeviceSize(v.offset) * sizeof(float),
                       .size = v.shape.elements() * sizeof(float)};
}

std::span<const ShapeName> FaceTracker::shapeNames() {
    static const std::vector<ShapeName> names = makeShapeNames();
    return names;
}

std::uint64_t FaceTracker::framesRun() const {
    return model_->framesRun();
}

} // namespace vkface
