#include "renderer/device_image.hpp"

#include <fmt/format.h>

namespace vkface::renderer {

Result<DeviceImage> DeviceImage::create(DeviceContext& device, VkExtent2D extent, VkFormat format,
                                        VkImageUsageFlags usage, VkImageAspectFlags aspect, std::string_view name) {
    VKFACE_CHECK(extent.width > 0 && extent.height > 0);
    const VkDevice vk = device.device();
    DeviceImage out;
    out.extent_ = extent;
    out.format_ = format;

    VkImageCreateInfo info{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
    info.imageType = VK_IMAGE_TYPE_2D;
    info.format = format;
    info.extent = {extent.width, extent.height, 1};
    info.mipLevels = 1;
    info.arrayLayers = 1;
    info.samples = VK_SAMPLE_COUNT_1_BIT;
    info.tiling = VK_IMAGE_TILING_OPTIMAL;
    info.usage = usage;
    info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    info.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
    VkImage image = VK_NULL_HANDLE;
    VK_TRY(vkCreateImage(vk, &info, nullptr, &image),
           fmt::format("creating the {}×{} image '{}'", extent.width, extent.height, name));
    out.image_ = UniqueImage(vk, image);
    device.setName(image, VK_OBJECT_TYPE_IMAGE, name);

    VkMemoryRequirements reqs;
    vkGetImageMemoryRequirements(vk, image, &reqs);
    VKFACE_ASSIGN(out.memory_,
                  DeviceMemory::allocate(device, reqs, MemoryUse::Device, fmt::format("image '{}'", name)));
    VK_TRY(vkBindImageMemory(vk, image, out.memory_.handle(), 0),
           fmt::format("binding memory to the image '{}'", name));

    VkImageViewCreateInfo viewInfo{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
    viewInfo.image = image;
    viewInfo.viewType = VK_IMAGE_VIEW_TYPE_2D;
    viewInfo.format = format;
    viewInfo.subresourceRange = {aspect, 0, 1, 0, 1};
    VkImageView view = VK_NULL_HANDLE;
    VK_TRY(vkCreateImageView(vk, &viewInfo, nullptr, &view), fmt::format("creating a view of the image '{}'", name));
    out.view_ = UniqueImageView(vk, view);
    return out;
}

} // namespace vkface::renderer
