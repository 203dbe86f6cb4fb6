#include "engine/recorder.hpp"

#include "kernels/config.h"

#include <fmt/format.h>

namespace vkface {

namespace {
constexpr std::uint32_t kSetsPerPool = 256;
constexpr std::uint32_t kBuffersPerPool = kSetsPerPool * 8;
} // namespace

Result<DescriptorArena> DescriptorArena::create(DeviceContext& device, std::string_view name) {
    DescriptorArena arena;
    arena.device_ = &device;
    arena.name_ = name;
    VKFACE_TRY(arena.grow());
    return arena;
}

Result<void> DescriptorArena::grow() {
    const VkDescriptorPoolSize sizes[] = {{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, kBuffersPerPool},
                                          {VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, kSetsPerPool * 2},
                                          {VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, kSetsPerPool * 2}};
    VkDescriptorPoolCreateInfo info{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
    info.maxSets = kSetsPerPool;
    info.poolSizeCount = 3;
    info.pPoolSizes = sizes;
    VkDescriptorPool pool = VK_NULL_HANDLE;
    VK_TRY(vkCreateDescriptorPool(device_->device(), &info, nullptr, &pool),
           fmt::format("creating a descriptor pool for '{}'", name_));
    device_->setName(pool, VK_OBJECT_TYPE_DESCRIPTOR_POOL, fmt::format("{} [{}]", name_, pools_.size()));
    pools_.emplace_back(device_->device(), pool);
    return {};
}

Result<VkDescriptorSet> DescriptorArena::allocate(VkDescriptorSetLayout layout) {
    VkDescriptorSetAllocateInfo info{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
    info.descriptorPool = pools_.back().get();
    info.descriptorSetCount = 1;
    info.pSetLayouts = &layout;
    VkDescriptorSet set = VK_NULL_HANDLE;
    VkResult r = vkAllocateDescriptorSets(device_->device(), &info, &set);
    if (r == VK_ERROR_OUT_OF_POOL_MEMORY || r == VK_ERROR_FRAGMENTED_POOL) {
        VKFACE_TRY(grow());
        info.descriptorPool = pools_.back().get();
        r = vkAllocateDescriptorSets(device_->device(), &info, &set);
    }
    VK_TRY(r, fmt::format("allocating a descriptor set for '{}'", name_));
    ++allocated_;
    return set;
}

void DescriptorArena::reset() {
    for (const UniqueDescriptorPool& pool : pools_) {
        vkResetDescriptorPool(device_->device(), pool.get(), 0);
    }
    allocated_ = 0;
    views_.clear();
}

BoundView bindView(const DeviceContext& device, const TensorView& v) {
    VKFACE_CHECK(v.fitsBuffer());
    constexpr std::uint64_t elementBytes = 4; // float32
    const std::uint64_t align = std::max<std::uint64_t>(device.limits().minStorageBufferOffsetAlignment, elementBytes);
    const std::uint64_t begin = std::uint64_t(v.offset) * elementBytes;
    const std::uint64_t end =
        (std::uint64_t(v.offset) + std::uint64_t(v.shape.n - 1) * v.batchStride + v.shape.perItem()) * elementBytes;
    const std::uint64_t base = begin / align * align;
    BoundView b;
    b.binding = {v.buffer, base, end - base};
    b.view = v;
    b.view.offset = static_cast<std::uint32_t>((begin - base) / elementBytes);
    b.view.bufferBytes = end - base;
    return b;
}

bool texelViewFits(const DeviceContext& device, std::uint64_t floats) {
    // The view may start up to one alignment before the first element.
    const std::uint64_t slack = std::max<std::uint64_t>(device.limits().minTexelBufferOffsetAlignment, 4) / 4;
    return floats + slack <= device.limits().maxTexelBufferElements;
}

bool byteViewFits(const DeviceContext& device, std::uint64_t bytes) {
    // The view may start up to one alignment before the first byte.
    const std::uint64_t slack = std::max<std::uint64_t>(device.limits().minTexelBufferOffsetAlignment, 1);
    return bytes + slack <= device.limits().maxTexelBufferElements;
}

std::uint32_t texelBatchRun(const DeviceContext& device, const TensorView& v) {
    std::uint32_t run = v.shape.n;
    while (run > 1 && !texelViewFits(device, std::uint64_t(run - 1) * v.batchStride + v.shape.perItem())) {
        run = (run + 1) / 2;
    }
    return run;
}

BoundView Recorder::texelView(const TensorView& v, bool vec4) {
    VKFACE_CHECK(v.fitsBuffer());
    const std::uint64_t texel = vec4 ? 16 : 4;
    const std::uint64_t align = std::max<std::uint64_t>(device_->limits().minTexelBufferOffsetAlignment, texel);
    const std::uint64_t begin = std::uint64_t(v.offset) * 4;
    std::uint64_t end =
        (std::uint64_t(v.offset) + std::uint64_t(v.shape.n - 1) * v.batchStride + v.shape.perItem()) * 4;
    end = (end + texel - 1) / texel * texel;
    VKFACE_CHECK_MSG(end <= v.bufferBytes, "a texel view past the end of its buffer");
    const std::uint64_t base = begin / align * align;
    VKFACE_CHECK_MSG(texelViewFits(*device_, (end - begin) / 4), "a tensor too large for one texel view");
    BoundView b;
    b.binding = {v.buffer, base, end - base, VK_NULL_HANDLE};
    b.view = v;
    b.view.offset = static_cast<std::uint32_t>((begin - base) / 4);
    b.view.bufferBytes = end - base;
    attachView(b.binding, vec4 ? VK_FORMAT_R32G32B32A32_SFLOAT : VK_FORMAT_R32_SFLOAT, "a tensor's texels");
    return b;
}

Recorder::ByteView Recorder::byteView(VkBuffer buffer, VkDeviceSize begin, VkDeviceSize end, std::uint32_t texelBytes) {
    VKFACE_CHECK(buffer != VK_NULL_HANDLE && end > begin);
    VKFACE_CHECK(texelBytes == 1 || texelBytes == 4 || texelBytes == 16);
    VKFACE_CHECK_MSG(byteViewFits(*device_, end - begin), "bytes too many for one texel view");
    const VkDeviceSize texel = texelBytes;
    const VkDeviceSize align = std::max<VkDeviceSize>(device_->limits().minTexelBufferOffsetAlignment, texel);
    const VkDeviceSize base = begin / align * align;
    end = (end + texel - 1) / texel * texel;
    ByteView b;
    b.binding = {buffer, base, end - base, VK_NULL_HANDLE};
    b.first = static_cast<std::uint32_t>(begin - base);
    const VkFormat format =
        texelBytes == 1 ? VK_FORMAT_R8_UINT : (texelBytes == 4 ? VK_FORMAT_R32_UINT : VK_FORMAT_R32G32B32A32_UINT);
    attachView(b.binding, format, texelBytes == 1 ? "bytes" : (texelBytes == 4 ? "words" : "16-byte texels"));
    return b;
}

void Recorder::attachView(BufferBinding& binding, VkFormat format, std::string_view name) {
    if (error_) {
        return;
    }
    Result<UniqueBufferView> view =
        createBufferView(*device_, binding.buffer, binding.offset, binding.range, format, name);
    if (!view) {
        error_ = std::move(view).error();
        return;
    }
    binding.texel = view->get();
    arena_->keep(std::move(view).value());
}

Groups groupsFor(std::uint64_t items, std::uint32_t perGroup, std::uint32_t z) {
    const std::uint64_t groups = (items + perGroup - 1) / perGroup;
    Groups g;
    g.z = z;
    if (groups <= VKFACE_MAX_GROUPS_X) {
        g.x = static_cast<std::uint32_t>(std::max<std::uint64_t>(groups, 1));
        return g;
    }
    g.x = VKFACE_MAX_GROUPS_X;
    g.y = static_cast<std::uint32_t>((groups + VKFACE_MAX_GROUPS_X - 1) / VKFACE_MAX_GROUPS_X);
    return g;
}

void Recorder::dispatch(const ComputePipeline& pipeline, std::span<const BufferBinding> buffers,
                        std::span<const std::byte> push, Groups groups, const DispatchInfo& info) {
    VKFACE_CHECK(buffers.size() == pipeline.bindings());
    VKFACE_CHECK(push.size() == pipeline.pushBytes());
    const std::uint32_t* maxGroups = device_->limits().maxComputeWorkGroupCount;
    VKFACE_CHECK(groups.x <= maxGroups[0] && groups.y <= maxGroups[1] && groups.z <= maxGroups[2]);
    if (error_) {
        return;
    }
    Result<VkDescriptorSet> set = arena_->allocate(pipeline.setLayout());
    if (!set) {
        error_ = std::move(set).error();
        return;
    }
    std::vector<VkDescriptorBufferInfo> infos(buffers.size());
    std::vector<VkWriteDescriptorSet> writes(buffers.size());
    for (std::size_t i = 0; i < buffers.size(); ++i) {
        VKFACE_CHECK(buffers[i].buffer != VK_NULL_HANDLE);
        infos[i] = {buffers[i].buffer, buffers[i].offset, buffers[i].range};
        writes[i] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
        writes[i].dstSet = set.value();
        writes[i].dstBinding = static_cast<std::uint32_t>(i);
        writes[i].descriptorCount = 1;
        writes[i].descriptorType = pipeline.descriptorType(static_cast<std::uint32_t>(i));
        if (writes[i].descriptorType == VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER) {
            VKFACE_CHECK_MSG(buffers[i].texel != VK_NULL_HANDLE, "a texel-buffer binding needs a buffer view");
            writes[i].pTexelBufferView = &buffers[i].texel;
        } else {
            writes[i].pBufferInfo = &infos[i];
        }
    }
    vkUpdateDescriptorSets(device_->device(), static_cast<std::uint32_t>(writes.size()), writes.data(), 0, nullptr);

    if (observer_) {
        observer_->beforeDispatch(cmd_, info);
    }
    vkCmdBindPipeline(cmd_, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.pipeline());
    VkDescriptorSet vkSet = set.value();
    vkCmdBindDescriptorSets(cmd_, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.layout(), 0, 1, &vkSet, 0, nullptr);
    if (!push.empty()) {
        vkCmdPushConstants(cmd_, pipeline.layout(), VK_SHADER_STAGE_COMPUTE_BIT, 0,
                           static_cast<std::uint32_t>(push.size()), push.data());
    }
    vkCmdDispatch(cmd_, groups.x, groups.y, groups.z);
    if (observer_) {
        observer_->afterDispatch(cmd_, info);
    }
    ++dispatches_;
}

void Recorder::barrier(VkPipelineStageFlags srcStages, VkAccessFlags srcAccess, VkPipelineStageFlags dstStages,
                       VkAccessFlags dstAccess) {
    VkMemoryBarrier b{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    b.srcAccessMask = srcAccess;
    b.dstAccessMask = dstAccess;
    ++barriers_;
    vkCmdPipelineBarrier(cmd_, srcStages, dstStages, 0, 1, &b, 0, nullptr, 0, nullptr);
    if (observer_) {
        observer_->afterBarrier(cmd_);
    }
}

void Recorder::computeBarrier() {
    barrier(VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
            VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT);
}

void Recorder::fail(Error error) {
    if (!error_) {
        error_ = std::move(error);
    }
}

Result<void> Recorder::finish() {
    if (error_) {
        return *error_;
    }
    return {};
}

} // namespace vkface
