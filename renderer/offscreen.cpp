#include "renderer/offscreen.hpp"

#include <fmt/format.h>

namespace vkface::renderer {

namespace {
constexpr VkFormat kColorFormat = VK_FORMAT_R8G8B8A8_SRGB;
} // namespace

Result<OffscreenRenderer> OffscreenRenderer::create(DeviceContext& device, const GpuAvatar& avatar, std::uint32_t width,
                                                    std::uint32_t height) {
    if (width == 0 || height == 0 || width > 8192 || height > 8192) {
        return makeError(fmt::format("cannot render a {}×{} image: width and height must be 1 to 8192", width, height));
    }
    const VkDevice vk = device.device();
    OffscreenRenderer out;
    out.device_ = &device;
    out.avatar_ = &avatar;
    out.extent_ = {width, height};
    const std::string name = fmt::format("offscreen {}×{} ({})", width, height, avatar.name());

    VKFACE_ASSIGN(VkFormat depthFormat, chooseDepthFormat(device));
    VKFACE_ASSIGN(out.pipeline_, MeshPipeline::create(
                                     device, {kColorFormat, depthFormat, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL}, name));
    VKFACE_ASSIGN(out.color_, DeviceImage::create(device, out.extent_, kColorFormat,
                                                  VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
                                                  VK_IMAGE_ASPECT_COLOR_BIT, name + " colour"));
    VKFACE_ASSIGN(out.depth_,
                  DeviceImage::create(device, out.extent_, depthFormat, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT,
                                      VK_IMAGE_ASPECT_DEPTH_BIT, name + " depth"));
    const VkImageView views[] = {out.color_.view(), out.depth_.view()};
    VkFramebufferCreateInfo fbInfo{VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO};
    fbInfo.renderPass = out.pipeline_.renderPass();
    fbInfo.attachmentCount = 2;
    fbInfo.pAttachments = views;
    fbInfo.width = width;
    fbInfo.height = height;
    fbInfo.layers = 1;
    VkFramebuffer framebuffer = VK_NULL_HANDLE;
    VK_TRY(vkCreateFramebuffer(vk, &fbInfo, nullptr, &framebuffer), "creating the offscreen framebuffer");
    out.framebuffer_ = UniqueFramebuffer(vk, framebuffer);

    VKFACE_ASSIGN(out.readback_,
                  Buffer::create(device, VkDeviceSize(width) * height * 4, VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                                 MemoryUse::Readback, name + " readback"));
    VKFACE_ASSIGN(out.uniforms_, FrameUniformBuffer::create(device, out.pipeline_, name + " uniforms"));
    VKFACE_ASSIGN(out.hostWeights_, HostWeights::create(device, avatar.inputCount(), name + " weights"));
    out.source_ = out.hostWeights_.source();
    VKFACE_ASSIGN(out.arena_, DescriptorArena::create(device, name));

    VkCommandPoolCreateInfo poolInfo{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    poolInfo.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    poolInfo.queueFamilyIndex = device.queueFamily();
    VkCommandPool pool = VK_NULL_HANDLE;
    VK_TRY(vkCreateCommandPool(vk, &poolInfo, nullptr, &pool), "creating the offscreen command pool");
    out.commandPool_ = UniqueCommandPool(vk, pool);
    VkCommandBufferAllocateInfo alloc{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    alloc.commandPool = pool;
    alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    alloc.commandBufferCount = 1;
    VK_TRY(vkAllocateCommandBuffers(vk, &alloc, &out.commandBuffer_), "allocating the offscreen command buffer");

    VkFenceCreateInfo fenceInfo{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    VkFence fence = VK_NULL_HANDLE;
    VK_TRY(vkCreateFence(vk, &fenceInfo, nullptr, &fence), "creating the offscreen fence");
    out.fence_ = UniqueFence(vk, fence);
    return out;
}

void OffscreenRenderer::setWeights(std::span<const float> weights) {
    hostWeights_.set(weights);
    if (source_.buffer != hostWeights_.source().buffer) {
        source_ = hostWeights_.source();
        recorded_ = false;
    }
}

void OffscreenRenderer::bindWeights(WeightSource source) {
    VKFACE_CHECK(source.buffer != VK_NULL_HANDLE);
    if (source.buffer != source_.buffer || source.elementOffset != source_.elementOffset) {
        source_ = source;
        recorded_ = false;
    }
}

Result<void> OffscreenRenderer::record(const glm::vec3& clear) {
    // Every earlier submission of the command buffer has been waited for, so its descriptor sets can go.
    arena_.reset();
    VK_TRY(vkResetCommandBuffer(commandBuffer_, 0), "resetting the offscreen command buffer");
    VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    VK_TRY(vkBeginCommandBuffer(commandBuffer_, &begin), "beginning the offscreen command buffer");
    Recorder recorder(*device_, commandBuffer_, arena_);
    avatar_->record(recorder, source_);
    VKFACE_TRY(recorder.finish());
    pipeline_.recordDraw(commandBuffer_, framebuffer_.get(), extent_, clear, *avatar_, uniforms_.set());

    VkBufferImageCopy region{};
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    region.imageExtent = {extent_.width, extent_.height, 1};
    vkCmdCopyImageToBuffer(commandBuffer_, color_.image(), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, readback_.handle(), 1,
                           &region);
    VkMemoryBarrier toHost{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    toHost.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    toHost.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
    vkCmdPipelineBarrier(commandBuffer_, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &toHost, 0,
                         nullptr, 0, nullptr);
    VK_TRY(vkEndCommandBuffer(commandBuffer_), "recording the offscreen frame");
    recorded_ = true;
    recordedClear_ = clear;
    return {};
}

Result<void> OffscreenRenderer::draw(const FrameSetup& setup) {
    if (!recorded_ || setup.clearColor != recordedClear_) {
        VKFACE_TRY(record(setup.clearColor));
    }
    uniforms_.write(setup.uniforms);
    const VkFence fence = fence_.get();
    VK_TRY(vkResetFences(device_->device(), 1, &fence), "resetting the offscreen fence");
    VkSubmitInfo submit{VK_STRUCTURE_TYPE_SUBMIT_INFO};
    submit.commandBufferCount = 1;
    submit.pCommandBuffers = &commandBuffer_;
    VKFACE_TRY(device_->queueSubmit(submit, fence, "an offscreen frame"));
    return device_->waitFence(fence, "an offscreen frame");
}

Image OffscreenRenderer::image(bool gray) const {
    Image out;
    out.width = extent_.width;
    out.height = extent_.height;
    out.channels = gray ? 1 : 3;
    const std::size_t pixels = std::size_t(extent_.width) * extent_.height;
    out.pixels.resize(pixels * out.channels);
    const auto* src = static_cast<const std::uint8_t*>(readback_.mapped());
    std::uint8_t* dst = out.pixels.data();
    if (gray) {
        for (std::size_t i = 0; i < pixels; ++i) {
            dst[i] = src[4 * i];
        }
    } else {
        for (std::size_t i = 0; i < pixels; ++i) {
            dst[3 * i] = src[4 * i];
            dst[3 * i + 1] = src[4 * i + 1];
            dst[3 * i + 2] = src[4 * i + 2];
        }
    }
    return out;
}

Result<Image> OffscreenRenderer::render(const FrameSetup& setup) {
    VKFACE_TRY(draw(setup));
    return image(setup.infrared);
}

} // namespace vkface::renderer
