// Headless rendering of a GpuAvatar into an image of its own, read back to the host: for PNG and video
// output, for the synthetic user's training images and for tests. Each frame runs the deform passes and the
// raster pass in one submission and waits for it.
//
// The weights come from the renderer's own host buffer (setWeights) or from any device buffer (bindWeights:
// the networks' output, read in place). The avatar must outlive the renderer. One thread at a time.
#pragma once

#include "engine/recorder.hpp"
#include "renderer/device_image.hpp"
#include "renderer/gpu_avatar.hpp"
#include "renderer/image_io.hpp"
#include "renderer/mesh_pipeline.hpp"
#include "renderer/scene.hpp"

#include <span>

namespace vkface::renderer {

class OffscreenRenderer {
public:
    static Result<OffscreenRenderer> create(DeviceContext& device, const GpuAvatar& avatar, std::uint32_t width,
                                            std::uint32_t height);

    OffscreenRenderer() = default;
    OffscreenRenderer(OffscreenRenderer&&) noexcept = default;
    OffscreenRenderer& operator=(OffscreenRenderer&&) noexcept = default;

    // Host path: `weights` (avatar.inputCount() of them) are copied into the renderer's buffer, which the
    // following frames read (and which becomes the source again if bindWeights() had replaced it).
    void setWeights(std::span<const float> weights);
    // Device path: the following frames read `source` directly. The caller keeps the buffer alive and has
    // finished writing it (on the same queue, or waited for) before render() is called.
    void bindWeights(WeightSource source);

    // Renders one frame and waits for it; the image is RGB, or gray for an infrared view.
    Result<Image> render(const FrameSetup& setup);
    // The same without converting the pixels for the host (for timing the device's part).
    Result<void> draw(const FrameSetup& setup);
    // The pixels of the last frame drawn.
    Image image(bool gray) const;

    std::uint32_t width() const { return extent_.width; }
    std::uint32_t height() const { return extent_.height; }

private:
    Result<void> record(const glm::vec3& clear);

    DeviceContext* device_ = nullptr;
    const GpuAvatar* avatar_ = nullptr;
    VkExtent2D extent_{0, 0};
    WeightSource source_;
    bool recorded_ = false;
    glm::vec3 recordedClear_{-1.0f};

    MeshPipeline pipeline_;
    DeviceImage color_;
    DeviceImage depth_;
    UniqueFramebuffer framebuffer_;
    Buffer readback_;
    FrameUniformBuffer uniforms_;
    HostWeights hostWeights_;
    DescriptorArena arena_;
    UniqueCommandPool commandPool_;
    VkCommandBuffer commandBuffer_ = VK_NULL_HANDLE; // freed with the pool
    UniqueFence fence_;
};

} // namespace vkface::renderer
