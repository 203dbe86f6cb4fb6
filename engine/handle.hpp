// Move-only owners of Vulkan handles. `Unique<VkBuffer, vkDestroyBuffer>` destroys its buffer
// exactly once; there are no "should free" flags and no shared ownership. The destroy function is named
// by reference because volk's entry points are function pointers filled in at run time.
#pragma once

#include "engine/vulkan.hpp"

#include <utility>

namespace vkface {

template <class Handle, auto& Destroy, class Parent = VkDevice>
class Unique {
public:
    Unique() = default;
    Unique(Parent device, Handle handle)
        : device_(device)
        , handle_(handle) {}
    Unique(Unique&& other) noexcept
        : device_(std::exchange(other.device_, VK_NULL_HANDLE))
        , handle_(std::exchange(other.handle_, VK_NULL_HANDLE)) {}
    Unique& operator=(Unique&& other) noexcept {
        if (this != &other) {
            reset();
            device_ = std::exchange(other.device_, VK_NULL_HANDLE);
            handle_ = std::exchange(other.handle_, VK_NULL_HANDLE);
        }
        return *this;
    }
    Unique(const Unique&) = delete;
    Unique& operator=(const Unique&) = delete;
    ~Unique() { reset(); }

    Handle get() const { return handle_; }
    explicit operator bool() const { return handle_ != VK_NULL_HANDLE; }

    void reset() {
        if (handle_ != VK_NULL_HANDLE) {
            Destroy(device_, handle_, nullptr);
            handle_ = VK_NULL_HANDLE;
        }
    }

private:
    Parent device_ = VK_NULL_HANDLE;
    Handle handle_ = VK_NULL_HANDLE;
};

// The instance and the device, which have no parent.
template <class Handle, auto& Destroy>
class UniqueRoot {
public:
    UniqueRoot() = default;
    explicit UniqueRoot(Handle handle)
        : handle_(handle) {}
    UniqueRoot(UniqueRoot&& other) noexcept
        : handle_(std::exchange(other.handle_, VK_NULL_HANDLE)) {}
    UniqueRoot& operator=(UniqueRoot&& other) noexcept {
        if (this != &other) {
            reset();
            handle_ = std::exchange(other.handle_, VK_NULL_HANDLE);
        }
        return *this;
    }
    UniqueRoot(const UniqueRoot&) = delete;
    UniqueRoot& operator=(const UniqueRoot&) = delete;
    ~UniqueRoot() { reset(); }

    Handle get() const { return handle_; }
    explicit operator bool() const { return handle_ != VK_NULL_HANDLE; }
    void reset() {
        if (handle_ != VK_NULL_HANDLE) {
            Destroy(handle_, nullptr);
            handle_ = VK_NULL_HANDLE;
        }
    }

private:
    Handle handle_ = VK_NULL_HANDLE;
};

using UniqueBuffer = Unique<VkBuffer, vkDestroyBuffer>;
using UniqueBufferView = Unique<VkBufferView, vkDestroyBufferView>;
using UniqueMemory = Unique<VkDeviceMemory, vkFreeMemory>;
using UniqueShaderModule = Unique<VkShaderModule, vkDestroyShaderModule>;
using UniquePipeline = Unique<VkPipeline, vkDestroyPipeline>;
using UniquePipelineLayout = Unique<VkPipelineLayout, vkDestroyPipelineLayout>;
using UniqueDescriptorSetLayout = Unique<VkDescriptorSetLayout, vkDestroyDescriptorSetLayout>;
using UniqueDescriptorPool = Unique<VkDescriptorPool, vkDestroyDescriptorPool>;
using UniqueCommandPool = Unique<VkCommandPool, vkDestroyCommandPool>;
using UniqueFence = Unique<VkFence, vkDestroyFence>;
using UniqueSemaphore = Unique<VkSemaphore, vkDestroySemaphore>;
using UniqueQueryPool = Unique<VkQueryPool, vkDestroyQueryPool>;
using UniquePipelineCache = Unique<VkPipelineCache, vkDestroyPipelineCache>;
using UniqueImage = Unique<VkImage, vkDestroyImage>;
using UniqueImageView = Unique<VkImageView, vkDestroyImageView>;
using UniqueSampler = Unique<VkSampler, vkDestroySampler>;
using UniqueRenderPass = Unique<VkRenderPass, vkDestroyRenderPass>;
using UniqueFramebuffer = Unique<VkFramebuffer, vkDestroyFramebuffer>;
using UniqueInstance = UniqueRoot<VkInstance, vkDestroyInstance>;
using UniqueDevice = UniqueRoot<VkDevice, vkDestroyDevice>;
using UniqueDebugMessenger = Unique<VkDebugUtilsMessengerEXT, vkDestroyDebugUtilsMessengerEXT, VkInstance>;

} // namespace vkface
