#include "engine/memory.hpp"

#include <cstring>
#include <fmt/format.h>

namespace vkface {

namespace {

struct MemoryChoice {
    VkMemoryPropertyFlags required = 0;
    VkMemoryPropertyFlags preferred = 0;
};

MemoryChoice choiceFor(MemoryUse use) {
    switch (use) {
    case MemoryUse::Device:
        return {VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT,
                VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT};
    case MemoryUse::Upload:
        return {VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT, 0};
    case MemoryUse::Readback:
        return {VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT,
                VK_MEMORY_PROPERTY_HOST_CACHED_BIT};
    }
    return {};
}

// The memory type allowed by `typeBits` with all of `required`, and as many of `preferred` as possible.
// A discrete GPU without host-visible device-local memory still gets device-local memory for kernels.
int findMemoryType(const VkPhysicalDeviceMemoryProperties& props, std::uint32_t typeBits, MemoryChoice choice) {
    int best = -1;
    int bestScore = -1;
    for (std::uint32_t i = 0; i < props.memoryTypeCount; ++i) {
        const VkMemoryPropertyFlags flags = props.memoryTypes[i].propertyFlags;
        if (!(typeBits & (1u << i)) || (flags & choice.required) != choice.required) {
            continue;
        }
        const int score = __builtin_popcount(flags & choice.preferred);
        if (score > bestScore) {
            best = static_cast<int>(i);
            bestScore = score;
        }
    }
    return best;
}

void transferBarrier(VkCommandBuffer cmd, VkPipelineStageFlags srcStage, VkAccessFlags srcAccess,
                     VkPipelineStageFlags dstStage, VkAccessFlags dstAccess) {
    VkMemoryBarrier barrier{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    barrier.srcAccessMask = srcAccess;
    barrier.dstAccessMask = dstAccess;
    vkCmdPipelineBarrier(cmd, srcStage, dstStage, 0, 1, &barrier, 0, nullptr, 0, nullptr);
}

constexpr VkPipelineStageFlags kShaderStages =
    VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_VERTEX_SHADER_BIT | VK_PIPELINE_STAGE_FRAGMENT_SHADER_BIT;
constexpr VkAccessFlags kShaderAccess = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT;

} // namespace

Result<DeviceMemory> DeviceMemory::allocate(DeviceContext& device, const VkMemoryRequirements& reqs, MemoryUse use,
                                            std::string_view name) {
    VkPhysicalDeviceMemoryProperties props;
    vkGetPhysicalDeviceMemoryProperties(device.physicalDevice(), &props);
    const int type = findMemoryType(props, reqs.memoryTypeBits, choiceFor(use));
    if (type < 0) {
        return makeError(fmt::format("the device has no memory type suitable for '{}'", name),
                         VK_ERROR_FEATURE_NOT_PRESENT);
    }
    DeviceMemory out;
    VKFACE_TRY(device.reserveMemory(reqs.size, name));
    out.reservation_ = Reservation(&device, reqs.size);
    VkMemoryAllocateInfo alloc{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    alloc.allocationSize = reqs.size;
    alloc.memoryTypeIndex = static_cast<std::uint32_t>(type);
    VkDeviceMemory memory = VK_NULL_HANDLE;
    VK_TRY(vkAllocateMemory(device.device(), &alloc, nullptr, &memory),
           fmt::format("allocating {:.1f} MiB for '{}'", reqs.size / 1048576.0, name));
    out.memory_ = UniqueMemory(device.device(), memory);
    out.flags_ = props.memoryTypes[type].propertyFlags;
    device.setName(memory, VK_OBJECT_TYPE_DEVICE_MEMORY, name);
    return out;
}

Result<Buffer> Buffer::create(DeviceContext& device, VkDeviceSize size, VkBufferUsageFlags usage, MemoryUse use,
                              std::string_view name) {
    VKFACE_CHECK(size > 0);
    if (size > device.limits().deviceLocalHeapBytes) {
        return makeError(fmt::format("buffer '{}' needs {:.1f} MiB, more than the device's whole memory ({:.1f} MiB) "
                                     "(the device has run out of memory; use a smaller network configuration or "
                                     "--precision fp16, or pick another device with --device)",
                                     name, size / 1048576.0, device.limits().deviceLocalHeapBytes / 1048576.0),
                         VK_ERROR_OUT_OF_DEVICE_MEMORY);
    }
    const VkDevice vk = device.device();
    Buffer out;

    // Whole 16-byte texels, so that a kernel may read any tensor in the buffer as vec4 texels
    // (Recorder::texelView); what lies past the requested size is never used.
    VkBufferCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    info.size = (size + 15) / 16 * 16;
    info.usage = usage;
    info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    VkBuffer buffer = VK_NULL_HANDLE;
    VK_TRY(vkCreateBuffer(vk, &info, nullptr, &buffer), fmt::format("creating buffer '{}'", name));
    out.buffer_ = UniqueBuffer(vk, buffer);
    device.setName(buffer, VK_OBJECT_TYPE_BUFFER, name);

    VkMemoryRequirements reqs;
    vkGetBufferMemoryRequirements(vk, buffer, &reqs);
    Result<DeviceMemory> memory = DeviceMemory::allocate(device, reqs, use, fmt::format("buffer '{}'", name));
    if (!memory) {
        return std::move(memory).error();
    }
    out.memory_ = std::move(memory).value();
    VK_TRY(vkBindBufferMemory(vk, buffer, out.memory_.handle(), 0), fmt::format("binding memory to buffer '{}'", name));

    if (out.memory_.flags() & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT) {
        VK_TRY(vkMapMemory(vk, out.memory_.handle(), 0, VK_WHOLE_SIZE, 0, &out.mapped_),
               fmt::format("mapping buffer '{}'", name));
        out.coherent_ = (out.memory_.flags() & VK_MEMORY_PROPERTY_HOST_COHERENT_BIT) != 0;
    }
    out.size_ = size;
    out.allocatedSize_ = info.size;
    return out;
}

Result<SplitBuffer> SplitBuffer::create(DeviceContext& device, VkDeviceSize size, VkDeviceSize granularity,
                                        VkBufferUsageFlags usage, MemoryUse use, std::string_view name,
                                        VkDeviceSize maxChunkBytes) {
    VKFACE_CHECK(size > 0 && granularity > 0);
    const VkDeviceSize limit = maxChunkBytes ? maxChunkBytes : device.limits().maxStorageBufferRange;
    const VkDeviceSize perChunk = (limit / granularity) * granularity;
    if (perChunk == 0) {
        return makeError(fmt::format("buffer '{}' cannot be split: one unit of {} bytes exceeds the device's largest "
                                     "storage-buffer binding ({} bytes)",
                                     name, granularity, limit),
                         VK_ERROR_FEATURE_NOT_PRESENT);
    }
    SplitBuffer out;
    out.size_ = size;
    for (VkDeviceSize offset = 0; offset < size; offset += perChunk) {
        const VkDeviceSize bytes = std::min(perChunk, size - offset);
        const std::string chunkName =
            size > perChunk ? fmt::format("{} [part {}]", name, out.chunks_.size()) : std::string(name);
        VKFACE_ASSIGN(Buffer chunk, Buffer::create(device, bytes, usage, use, chunkName));
        out.chunks_.push_back(std::move(chunk));
        out.offsets_.push_back(offset);
    }
    return out;
}

Result<void> uploadBytes(DeviceContext& device, const Buffer& dst, VkDeviceSize dstOffset,
                         std::span<const std::byte> bytes) {
    VKFACE_CHECK(dstOffset + bytes.size() <= dst.size());
    if (bytes.empty()) {
        return {};
    }
    if (dst.mapped() && dst.hostCoherent()) {
        std::memcpy(static_cast<std::byte*>(dst.mapped()) + dstOffset, bytes.data(), bytes.size());
        return {};
    }
    VKFACE_ASSIGN(Buffer staging, Buffer::create(device, bytes.size(), VK_BUFFER_USAGE_TRANSFER_SRC_BIT,
                                                 MemoryUse::Upload, "upload staging"));
    std::memcpy(staging.mapped(), bytes.data(), bytes.size());
    return device.submitAndWait(
        [&](VkCommandBuffer cmd) {
            transferBarrier(cmd, kShaderStages, kShaderAccess, VK_PIPELINE_STAGE_TRANSFER_BIT,
                            VK_ACCESS_TRANSFER_WRITE_BIT);
            VkBufferCopy region{0, dstOffset, bytes.size()};
            vkCmdCopyBuffer(cmd, staging.handle(), dst.handle(), 1, &region);
            transferBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT, kShaderStages,
                            kShaderAccess);
        },
        "an upload");
}

Result<void> downloadBytes(DeviceContext& device, const Buffer& src, VkDeviceSize srcOffset, std::span<std::byte> out) {
    VKFACE_CHECK(srcOffset + out.size() <= src.size());
    if (out.empty()) {
        return {};
    }
    VKFACE_ASSIGN(Buffer staging, Buffer::create(device, out.size(), VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                                                 MemoryUse::Readback, "download staging"));
    VKFACE_TRY(device.submitAndWait(
        [&](VkCommandBuffer cmd) {
            transferBarrier(cmd, kShaderStages | VK_PIPELINE_STAGE_TRANSFER_BIT,
                            VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
                            VK_ACCESS_TRANSFER_READ_BIT);
            VkBufferCopy region{srcOffset, 0, out.size()};
            vkCmdCopyBuffer(cmd, src.handle(), staging.handle(), 1, &region);
            transferBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT,
                            VK_PIPELINE_STAGE_HOST_BIT, VK_ACCESS_HOST_READ_BIT);
        },
        "a download"));
    std::memcpy(out.data(), staging.mapped(), out.size());
    return {};
}

Result<void> fillWords(DeviceContext& device, const Buffer& dst, VkDeviceSize offset, VkDeviceSize size,
                       std::uint32_t word) {
    VKFACE_CHECK(offset % 4 == 0 && size % 4 == 0 && offset + size <= dst.size());
    return device.submitAndWait(
        [&](VkCommandBuffer cmd) {
            transferBarrier(cmd, kShaderStages, kShaderAccess, VK_PIPELINE_STAGE_TRANSFER_BIT,
                            VK_ACCESS_TRANSFER_WRITE_BIT);
            vkCmdFillBuffer(cmd, dst.handle(), offset, size, word);
            transferBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT, kShaderStages,
                            kShaderAccess);
        },
        "a buffer fill");
}

bool TexelView::fits(const DeviceContext& device, VkDeviceSize bytes) {
    return bytes % 16 == 0 && bytes / 16 <= device.limits().maxTexelBufferElements;
}

Result<UniqueBufferView> createBufferView(DeviceContext& device, VkBuffer buffer, VkDeviceSize offset,
                                          VkDeviceSize range, VkFormat format, std::string_view name) {
    VkBufferViewCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO};
    info.buffer = buffer;
    info.format = format;
    info.offset = offset;
    info.range = range;
    VkBufferView view = VK_NULL_HANDLE;
    VK_TRY(vkCreateBufferView(device.device(), &info, nullptr, &view),
           fmt::format("creating the texel view '{}'", name));
    device.setName(view, VK_OBJECT_TYPE_BUFFER_VIEW, name);
    return UniqueBufferView(device.device(), view);
}

Result<TexelView> TexelView::create(DeviceContext& device, const Buffer& buffer, VkFormat format,
                                    std::string_view name) {
    VKFACE_CHECK(format == VK_FORMAT_R32G32B32A32_UINT || format == VK_FORMAT_R32G32B32A32_SFLOAT);
    if (!fits(device, buffer.allocatedSize())) {
        return makeError(fmt::format("'{}': {} bytes are more texels than this device's largest texel buffer "
                                     "({} texels)",
                                     name, buffer.allocatedSize(), device.limits().maxTexelBufferElements),
                         VK_ERROR_FEATURE_NOT_PRESENT);
    }
    TexelView out;
    out.buffer_ = buffer.handle();
    VKFACE_ASSIGN(out.view_, createBufferView(device, buffer.handle(), 0, VK_WHOLE_SIZE, format, name));
    return out;
}

} // namespace vkface
