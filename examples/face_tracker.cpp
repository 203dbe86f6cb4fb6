// An application that embeds vkface: it creates its own Vulkan instance and device, as a VR application does
// (OpenXR would give them), hands them to vkface, runs the face tracker on camera frames and reads the weights
// both ways: as host floats, and from vkface's device buffer, copied in the application's own command buffer
// after the timeline semaphore vkface signals. Once vkface is gone the application goes on using its device.
//
//   face_tracker [--models DIR] [--frames N] [--out DIR] [--validation]
//
// The frames are synthetic (a moving pattern), made here; --out writes them (frames.txt, frames.bin) with the
// weights of each frame as the host read them (weights.bin) and as the device copy held them
// (weights_device.bin), 57 little-endian floats per frame. Exit status 1 on any error, a difference between
// the two readings, or a validation message.
#include <vulkan/vulkan.h>

#include "application_device.hpp"

#include <vkface/vkface.hpp>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

namespace {

constexpr std::uint32_t kMouthWidth = 160, kMouthHeight = 120; // RGB
constexpr std::uint32_t kEyeWidth = 80, kEyeHeight = 60;       // infrared, gray

struct Arguments {
    std::string models; // empty: random weights
    int frames = 6;
    std::string out;
    bool validation = false;
};

bool parse(int argc, char** argv, Arguments& a) {
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        const bool hasValue = i + 1 < argc;
        if (arg == "--models" && hasValue) {
            a.models = argv[++i];
        } else if (arg == "--frames" && hasValue) {
            a.frames = std::atoi(argv[++i]);
        } else if (arg == "--out" && hasValue) {
            a.out = argv[++i];
        } else if (arg == "--validation") {
            a.validation = true;
        } else {
            std::fprintf(stderr, "usage: face_tracker [--models DIR] [--frames N] [--out DIR] [--validation]\n");
            return false;
        }
    }
    if (a.frames < 1) {
        std::fprintf(stderr, "--frames needs a positive count\n");
        return false;
    }
    return true;
}

// A pattern that moves from frame to frame, so that the networks' two-frame input changes.
void makeFrames(int frame, std::vector<std::uint8_t>& mouth, std::vector<std::uint8_t>& eye) {
    mouth.resize(std::size_t(kMouthWidth) * kMouthHeight * 3);
    for (std::uint32_t y = 0; y < kMouthHeight; ++y) {
        for (std::uint32_t x = 0; x < kMouthWidth; ++x) {
            for (std::uint32_t c = 0; c < 3; ++c) {
                mouth[(std::size_t(y) * kMouthWidth + x) * 3 + c] = static_cast<std::uint8_t>(
                    x * 3 + y * 5 + c * 70 + frame * 11 + ((x / 16 + y / 16 + frame) % 2) * 60);
            }
        }
    }
    eye.resize(std::size_t(kEyeWidth) * kEyeHeight);
    for (std::uint32_t y = 0; y < kEyeHeight; ++y) {
        for (std::uint32_t x = 0; x < kEyeWidth; ++x) {
            eye[std::size_t(y) * kEyeWidth + x] = static_cast<std::uint8_t>(x * 7 + y * 2 + frame * 13);
        }
    }
}

bool check(VkResult r, const char* what) {
    if (r != VK_SUCCESS) {
        std::fprintf(stderr, "face_tracker: %s failed (VkResult %d)\n", what, r);
        return false;
    }
    return true;
}

// The application's own objects for reading the weights back: a host-visible buffer, a command pool, a fence.
struct Readback {
    VkDevice device = VK_NULL_HANDLE;
    VkBuffer buffer = VK_NULL_HANDLE;
    VkDeviceMemory memory = VK_NULL_HANDLE;
    VkCommandPool pool = VK_NULL_HANDLE;
    VkCommandBuffer cmd = VK_NULL_HANDLE;
    VkFence fence = VK_NULL_HANDLE;
    VkSemaphore timeline = VK_NULL_HANDLE;
    float* mapped = nullptr;
    VkDeviceSize size = 0;

    bool create(application::Device& app, VkDeviceSize bytes) {
        device = app.device;
        size = bytes;
        VkBufferCreateInfo bufferInfo{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
        bufferInfo.size = bytes;
        bufferInfo.usage = VK_BUFFER_USAGE_TRANSFER_DST_BIT;
        if (!check(vkCreateBuffer(device, &bufferInfo, nullptr, &buffer), "vkCreateBuffer")) {
            return false;
        }
        VkMemoryRequirements needs;
        vkGetBufferMemoryRequirements(device, buffer, &needs);
        VkMemoryAllocateInfo alloc{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
        alloc.allocationSize = needs.size;
        alloc.memoryTypeIndex = app.memoryType(needs.memoryTypeBits, VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT |
                                                                         VK_MEMORY_PROPERTY_HOST_COHERENT_BIT);
        void* pointer = nullptr;
        if (!check(vkAllocateMemory(device, &alloc, nullptr, &memory), "vkAllocateMemory") ||
            !check(vkBindBufferMemory(device, buffer, memory, 0), "vkBindBufferMemory") ||
            !check(vkMapMemory(device, memory, 0, bytes, 0, &pointer), "vkMapMemory")) {
            return false;
        }
        mapped = static_cast<float*>(pointer);
        VkCommandPoolCreateInfo poolInfo{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
        poolInfo.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
        poolInfo.queueFamilyIndex = app.queueFamily;
        VkCommandBufferAllocateInfo cmdInfo{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
        cmdInfo.commandBufferCount = 1;
        cmdInfo.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
        VkFenceCreateInfo fenceInfo{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
        VkSemaphoreTypeCreateInfo type{VK_STRUCTURE_TYPE_SEMAPHORE_TYPE_CREATE_INFO};
        type.semaphoreType = VK_SEMAPHORE_TYPE_TIMELINE;
        VkSemaphoreCreateInfo semaphoreInfo{VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO};
        semaphoreInfo.pNext = &type;
        if (!check(vkCreateCommandPool(device, &poolInfo, nullptr, &pool), "vkCreateCommandPool")) {
            return false;
        }
        cmdInfo.commandPool = pool;
        return check(vkAllocateCommandBuffers(device, &cmdInfo, &cmd), "vkAllocateCommandBuffers") &&
               check(vkCreateFence(device, &fenceInfo, nullptr, &fence), "vkCreateFence") &&
               check(vkCreateSemaphore(device, &semaphoreInfo, nullptr, &timeline), "vkCreateSemaphore");
    }

    // Records `record` into the command buffer and submits it under the application's queue lock, waiting for
    // and signalling the timeline (value 0: no wait), then waits for the fence.
    template <class Record>
    bool submit(application::Device& app, Record record, std::uint64_t waitValue, std::uint64_t signalValue) {
        VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
        begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
        if (!check(vkResetCommandBuffer(cmd, 0), "vkResetCommandBuffer") ||
            !check(vkBeginCommandBuffer(cmd, &begin), "vkBeginCommandBuffer")) {
            return false;
        }
        record(cmd);
        if (!check(vkEndCommandBuffer(cmd), "vkEndCommandBuffer")) {
            return false;
        }
        const VkPipelineStageFlags waitStage = VK_PIPELINE_STAGE_TRANSFER_BIT;
        VkTimelineSemaphoreSubmitInfo values{VK_STRUCTURE_TYPE_TIMELINE_SEMAPHORE_SUBMIT_INFO};
        values.waitSemaphoreValueCount = waitValue ? 1 : 0;
        values.pWaitSemaphoreValues = &waitValue;
        values.signalSemaphoreValueCount = 1;
        values.pSignalSemaphoreValues = &signalValue;
        VkSubmitInfo submitInfo{VK_STRUCTURE_TYPE_SUBMIT_INFO};
        submitInfo.pNext = &values;
        submitInfo.waitSemaphoreCount = waitValue ? 1 : 0;
        submitInfo.pWaitSemaphores = &timeline;
        submitInfo.pWaitDstStageMask = &waitStage;
        submitInfo.commandBufferCount = 1;
        submitInfo.pCommandBuffers = &cmd;
        submitInfo.signalSemaphoreCount = 1;
        submitInfo.pSignalSemaphores = &timeline;
        VkResult r;
        {
            std::lock_guard lock(app.queueMutex);
            r = vkQueueSubmit(app.queue, 1, &submitInfo, fence);
        }
        return check(r, "vkQueueSubmit") && check(vkWaitForFences(device, 1, &fence, VK_TRUE, UINT64_MAX), "waiting") &&
               check(vkResetFences(device, 1, &fence), "vkResetFences");
    }

    void destroy() {
        vkDestroySemaphore(device, timeline, nullptr);
        vkDestroyFence(device, fence, nullptr);
        vkDestroyCommandPool(device, pool, nullptr);
        vkDestroyBuffer(device, buffer, nullptr);
        vkFreeMemory(device, memory, nullptr);
    }
};

void writeFloats(std::ofstream& out, const float* values, std::size_t count) {
    out.write(reinterpret_cast<const char*>(values), static_cast<std::streamsize>(count * sizeof(float)));
}

// Runs vkface on the application's device; the Device and the FaceTracker are gone when it returns.
bool track(application::Device& app, Readback& readback, const Arguments& args, std::uint64_t& timelineValue) {
    vkface::Expected<std::unique_ptr<vkface::Device>> device = vkface::Device::adopt(app.vkfaceObjects());
    if (!device) {
        std::fprintf(stderr, "face_tracker: %s\n", device.status().message().c_str());
        return false;
    }
    std::printf("vkface %s on %s\n", vkface::version(), (*device)->describe().c_str());
    vkface::TrackerOptions options;
    options.models.folder = args.models;
    options.models.randomConfig = "small";
    options.mouth = {vkface::PixelFormat::Rgb8, kMouthWidth, kMouthHeight, 0};
    options.eye = {vkface::PixelFormat::Gray8, kEyeWidth, kEyeHeight, 0};
    vkface::Expected<std::unique_ptr<vkface::FaceTracker>> tracker = vkface::FaceTracker::create(**device, options);
    if (!tracker) {
        std::fprintf(stderr, "face_tracker: %s\n", tracker.status().message().c_str());
        return false;
    }
    std::printf("models: %s\n", (*tracker)->modelDescription().c_str());
    const vkface::BufferRange weights = (*tracker)->weightsBuffer();

    std::ofstream framesOut, hostOut, deviceOut;
    if (!args.out.empty()) {
        std::ofstream(args.out + "/frames.txt") << "mouth rgb8 " << kMouthWidth << ' ' << kMouthHeight << "\neye gray8 "
                                                << kEyeWidth << ' ' << kEyeHeight << "\nframes " << args.frames << '\n';
        framesOut.open(args.out + "/frames.bin", std::ios::binary);
        hostOut.open(args.out + "/weights.bin", std::ios::binary);
        deviceOut.open(args.out + "/weights_device.bin", std::ios::binary);
    }
    std::vector<std::uint8_t> mouth, eye;
    std::vector<float> host;
    for (int frame = 0; frame < args.frames; ++frame) {
        makeFrames(frame, mouth, eye);
        if (vkface::Status s = (*tracker)->setFrames(mouth, eye); !s) {
            std::fprintf(stderr, "face_tracker: %s\n", s.message().c_str());
            return false;
        }
        // vkface waits until the application's copy of the last frame is done, and signals when this one is.
        const std::uint64_t copied = timelineValue, computed = timelineValue + 1;
        if (vkface::Status s =
                (*tracker)->step({.wait = {readback.timeline, copied}, .signal = {readback.timeline, computed}});
            !s) {
            std::fprintf(stderr, "face_tracker: %s\n", s.message().c_str());
            return false;
        }
        vkface::Expected<std::vector<float>> read = (*tracker)->readWeights();
        if (!read) {
            std::fprintf(stderr, "face_tracker: %s\n", read.status().message().c_str());
            return false;
        }
        host = std::move(*read);
        // The application's renderer would bind the buffer; here its command buffer copies it to the host.
        auto copy = [&](VkCommandBuffer cmd) {
            VkBufferCopy region{weights.offset, 0, weights.size};
            vkCmdCopyBuffer(cmd, weights.buffer, readback.buffer, 1, &region);
            VkMemoryBarrier toHost{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
            toHost.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
            toHost.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
            vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &toHost, 0,
                                 nullptr, 0, nullptr);
        };
        if (!readback.submit(app, copy, computed, computed + 1)) {
            return false;
        }
        timelineValue = computed + 1;
        if (host.size() != vkface::FaceTracker::kWeightCount || weights.size != host.size() * sizeof(float) ||
            std::memcmp(host.data(), readback.mapped, weights.size) != 0) {
            std::fprintf(stderr,
                         "face_tracker: frame %d: the weights read on the host and copied on the device "
                         "differ\n",
                         frame);
            return false;
        }
        if (framesOut) {
            framesOut.write(reinterpret_cast<const char*>(mouth.data()), static_cast<std::streamsize>(mouth.size()));
            framesOut.write(reinterpret_cast<const char*>(eye.data()), static_cast<std::streamsize>(eye.size()));
            writeFloats(hostOut, host.data(), host.size());
            writeFloats(deviceOut, readback.mapped, host.size());
        }
    }
    // The strongest shapes of the last frame, under the names an avatar's blendshapes go by.
    const auto names = vkface::FaceTracker::shapeNames();
    std::vector<std::size_t> order(host.size());
    for (std::size_t i = 0; i < order.size(); ++i) {
        order[i] = i;
    }
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return host[a] > host[b]; });
    for (std::size_t k = 0; k < 3; ++k) {
        const vkface::ShapeName& n = names[order[k]];
        std::printf("%-24s %.4f (ARKit %s, Unified Expressions %s)\n", std::string(n.name).c_str(), host[order[k]],
                    n.arkit[0].empty() ? "-" : std::string(n.arkit[0]).c_str(),
                    n.unified[0].empty() ? "-" : std::string(n.unified[0]).c_str());
    }
    std::printf("frames: %llu, host and device weights equal\n",
                static_cast<unsigned long long>((*tracker)->framesRun()));
    return true;
}

} // namespace

int main(int argc, char** argv) {
    Arguments args;
    if (!parse(argc, argv, args)) {
        return 2;
    }
    std::string error;
    std::unique_ptr<application::Device> app = application::Device::create({.validation = args.validation}, error);
    if (!app) {
        std::fprintf(stderr, "face_tracker: %s\n", error.c_str());
        return 1;
    }
    Readback readback;
    std::uint64_t timelineValue = 0;
    bool ok = readback.create(*app, vkface::FaceTracker::kWeightCount * sizeof(float)) &&
              track(*app, readback, args, timelineValue);

    // vkface is gone; the application's device goes on working.
    if (ok) {
        auto fill = [&](VkCommandBuffer cmd) {
            vkCmdFillBuffer(cmd, readback.buffer, 0, readback.size, 0x3f800000u); // 1.0f
            VkMemoryBarrier toHost{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
            toHost.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
            toHost.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
            vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &toHost, 0,
                                 nullptr, 0, nullptr);
        };
        ok = readback.submit(*app, fill, timelineValue, timelineValue + 1);
        for (std::size_t i = 0; ok && i < vkface::FaceTracker::kWeightCount; ++i) {
            ok = readback.mapped[i] == 1.0f;
        }
        std::printf("%s\n", ok ? "the application's device works after vkface is gone"
                               : "face_tracker: the application's work after vkface failed");
    }
    if (readback.device) {
        vkDeviceWaitIdle(app->device);
        readback.destroy();
    }
    const int messages = app->validationMessages.load();
    app.reset();
    std::printf("validation messages: %d%s\n", messages, args.validation ? "" : " (validation off)");
    return ok && messages == 0 ? 0 : 1;
}
