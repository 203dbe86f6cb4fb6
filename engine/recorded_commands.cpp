#include "engine/recorded_commands.hpp"

#include <fmt/format.h>

namespace vkface {

Result<RecordedCommands> RecordedCommands::create(DeviceContext& device, std::string_view name, std::size_t count) {
    VKFACE_CHECK(count > 0);
    RecordedCommands rc;
    rc.device_ = &device;
    rc.name_ = name;
    VKFACE_ASSIGN(DescriptorArena arena, DescriptorArena::create(device, name));
    rc.descriptors_ = std::make_unique<DescriptorArena>(std::move(arena));

    VkCommandPoolCreateInfo poolInfo{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    poolInfo.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    poolInfo.queueFamilyIndex = device.queueFamily();
    VkCommandPool pool = VK_NULL_HANDLE;
    VK_TRY(vkCreateCommandPool(device.device(), &poolInfo, nullptr, &pool), "creating a command pool");
    rc.pool_ = UniqueCommandPool(device.device(), pool);
    device.setName(pool, VK_OBJECT_TYPE_COMMAND_POOL, name);

    VkFenceCreateInfo fenceInfo{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    VkFence fence = VK_NULL_HANDLE;
    VK_TRY(vkCreateFence(device.device(), &fenceInfo, nullptr, &fence), "creating a fence");
    rc.fence_ = UniqueFence(device.device(), fence);
    device.setName(fence, VK_OBJECT_TYPE_FENCE, name);

    rc.commands_.resize(count);
    rc.recorded_.assign(count, false);
    VkCommandBufferAllocateInfo alloc{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    alloc.commandPool = pool;
    alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    alloc.commandBufferCount = static_cast<std::uint32_t>(count);
    VK_TRY(vkAllocateCommandBuffers(device.device(), &alloc, rc.commands_.data()), "allocating command buffers");
    for (std::size_t i = 0; i < count; ++i) {
        device.setName(rc.commands_[i], VK_OBJECT_TYPE_COMMAND_BUFFER,
                       count == 1 ? std::string(name) : fmt::format("{} [{}]", name, i));
    }
    return rc;
}

RecordedCommands::~RecordedCommands() {
    if (device_ && fence_ && pending_) {
        VkFence fence = fence_.get();
        // A submission still running uses these command buffers and descriptor sets. Only one that was made:
        // the fence of commands never submitted is never signalled.
        vkWaitForFences(device_->device(), 1, &fence, VK_TRUE, UINT64_MAX);
    }
}

Result<void> RecordedCommands::record(std::size_t i, const std::function<Result<void>(Recorder&)>& body,
                                      Profiler* profiler, std::uint32_t slot) {
    VKFACE_CHECK(i < commands_.size());
    VkCommandBuffer cmd = commands_[i];
    recorded_[i] = false;
    VK_TRY(vkResetCommandBuffer(cmd, 0), "resetting a command buffer");
    VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    VK_TRY(vkBeginCommandBuffer(cmd, &begin), "beginning a command buffer");
    if (profiler) {
        profiler->begin(cmd, slot);
    }
    Recorder recorder(*device_, cmd, *descriptors_, profiler);
    Result<void> recordedOk = body(recorder);
    Result<void> finished = recorder.finish();
    const VkResult ended = vkEndCommandBuffer(cmd);
    VKFACE_TRY(recordedOk);
    VKFACE_TRY(finished);
    VK_TRY(ended, fmt::format("recording {}", name_));
    recorded_[i] = true;
    return {};
}

Result<void> RecordedCommands::submitAndWait(std::size_t i) {
    VKFACE_CHECK_MSG(i < commands_.size() && recorded_[i], "submitting a command buffer that was not recorded");
    VkFence fence = fence_.get();
    VK_TRY(vkResetFences(device_->device(), 1, &fence), "resetting a fence");
    VkSubmitInfo submit{VK_STRUCTURE_TYPE_SUBMIT_INFO};
    submit.commandBufferCount = 1;
    submit.pCommandBuffers = &commands_[i];
    VKFACE_TRY(device_->queueSubmit(submit, fence, name_));
    pending_ = true;
    VKFACE_TRY(device_->waitFence(fence, name_));
    pending_ = false;
    return {};
}

} // namespace vkface
