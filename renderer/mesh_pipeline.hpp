// The raster side: a render pass with colour and depth, the graphics pipeline that draws a GpuAvatar with
// mesh.vert/mesh.frag (one variant culling back faces, one for double-sided parts), and the per-frame uniform
// buffer it reads (render_config.h's FrameUniforms). Images and framebuffers belong to the caller (an
// offscreen target or a swapchain), which chooses the colour format and the layout the image ends in.
#pragma once

#include "engine/device.hpp"
#include "engine/handle.hpp"
#include "engine/memory.hpp"
#include "renderer/gpu_avatar.hpp"
#include "renderer/shaders/render_config.h"

#include <string>

namespace vkface::renderer {

// The first depth format of D32_SFLOAT, D24_UNORM_S8_UINT, D16_UNORM that the device can attach.
Result<VkFormat> chooseDepthFormat(const DeviceContext& device);

struct RenderPassDesc {
    VkFormat colorFormat = VK_FORMAT_R8G8B8A8_SRGB;
    VkFormat depthFormat = VK_FORMAT_D32_SFLOAT;
    // TRANSFER_SRC_OPTIMAL for images read back after the pass, PRESENT_SRC_KHR for a swapchain.
    VkImageLayout finalLayout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
};

class MeshPipeline {
public:
    static Result<MeshPipeline> create(DeviceContext& device, const RenderPassDesc& desc, std::string_view name);

    MeshPipeline() = default;
    MeshPipeline(MeshPipeline&&) noexcept = default;
    MeshPipeline& operator=(MeshPipeline&&) noexcept = default;

    VkRenderPass renderPass() const { return renderPass_.get(); }
    VkDescriptorSetLayout setLayout() const { return setLayout_.get(); }
    const RenderPassDesc& desc() const { return desc_; }

    // Begins the render pass on `framebuffer` (clearing to `clear`), draws every part of `avatar` with the
    // uniforms of `frameSet`, and ends the pass.
    void recordDraw(VkCommandBuffer cmd, VkFramebuffer framebuffer, VkExtent2D extent, const glm::vec3& clear,
                    const GpuAvatar& avatar, VkDescriptorSet frameSet) const;

private:
    RenderPassDesc desc_;
    UniqueRenderPass renderPass_;
    UniqueDescriptorSetLayout setLayout_;
    UniquePipelineLayout layout_;
    UniquePipeline culled_;
    UniquePipeline doubleSided_;
};

// One FrameUniforms block in host-visible memory with its descriptor set. write() copies straight into it:
// the caller makes sure no submitted frame that reads it is still running.
class FrameUniformBuffer {
public:
    static Result<FrameUniformBuffer> create(DeviceContext& device, const MeshPipeline& pipeline,
                                             std::string_view name);
    FrameUniformBuffer() = default;

    void write(const shaders::FrameUniforms& uniforms);
    VkDescriptorSet set() const { return set_; }

private:
    Buffer buffer_;
    UniqueDescriptorPool pool_;
    VkDescriptorSet set_ = VK_NULL_HANDLE;
};

} // namespace vkface::renderer
