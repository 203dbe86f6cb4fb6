// A 2-D image in device-local memory with one view: the renderer's colour and depth attachments. Its memory
// (engine/memory.hpp DeviceMemory) counts against the DeviceContext's budget like a Buffer's. Move-only;
// members are destroyed view first, then the image, then its memory.
#pragma once

#include "engine/device.hpp"
#include "engine/handle.hpp"
#include "engine/memory.hpp"

#include <string_view>

namespace vkface::renderer {

class DeviceImage {
public:
    static Result<DeviceImage> create(DeviceContext& device, VkExtent2D extent, VkFormat format,
                                      VkImageUsageFlags usage, VkImageAspectFlags aspect, std::string_view name);

    DeviceImage() = default;
    DeviceImage(DeviceImage&&) noexcept = default;
    DeviceImage& operator=(DeviceImage&&) noexcept = default;

    VkImage image() const { return image_.get(); }
    VkImageView view() const { return view_.get(); }
    VkExtent2D extent() const { return extent_; }
    VkFormat format() const { return format_; }

private:
    VkExtent2D extent_{0, 0};
    VkFormat format_ = VK_FORMAT_UNDEFINED;
    DeviceMemory memory_;
    UniqueImage image_;
    UniqueImageView view_;
};

} // namespace vkface::renderer
