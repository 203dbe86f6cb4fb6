// Device buffers and their memory. Every Buffer owns one VkBuffer and its own VkDeviceMemory, counted
// against the DeviceContext's memory budget. A logical buffer larger than one storage-buffer binding may
// address (maxStorageBufferRange; 128 MiB on lavapipe) is a SplitBuffer: chunks that each fit one binding.
#pragma once

#include "engine/device.hpp"
#include "engine/handle.hpp"

#include <cstddef>
#include <span>
#include <string_view>
#include <vector>

namespace vkface {

enum class MemoryUse {
    Device,   // read and written by kernels; host-visible too where the device offers it (UMA, lavapipe)
    Upload,   // staging for host writes
    Readback, // staging for host reads, cached where possible
};

// Buffers kernels read and write. Kernels may read any of them through a uniform texel buffer view too
// (TexelView for weights, Recorder::texelView for tensors).
constexpr VkBufferUsageFlags kStorageUsage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT |
                                             VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT |
                                             VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;

// One device-memory allocation counted against the DeviceContext's budget: freed, and its bytes returned to
// the budget, by its owner. Buffers and images (the renderer's attachments) hold their memory this way.
class DeviceMemory {
public:
    // A memory type allowed by `requirements`, chosen for `use` (device-local for kernels and attachments).
    static Result<DeviceMemory> allocate(DeviceContext& device, const VkMemoryRequirements& requirements, MemoryUse use,
                                         std::string_view name);

    DeviceMemory() = default;
    DeviceMemory(DeviceMemory&&) noexcept = default;
    DeviceMemory& operator=(DeviceMemory&&) noexcept = default;

    VkDeviceMemory handle() const { return memory_.get(); }
    VkMemoryPropertyFlags flags() const { return flags_; }
    explicit operator bool() const { return static_cast<bool>(memory_); }

private:
    // Returns its bytes to the device's budget (declared first: destroyed after the memory is freed).
    class Reservation {
    public:
        Reservation() = default;
        Reservation(DeviceContext* device, std::uint64_t bytes)
            : device_(device)
            , bytes_(bytes) {}
        Reservation(Reservation&& o) noexcept
            : device_(std::exchange(o.device_, nullptr))
            , bytes_(o.bytes_) {}
        Reservation& operator=(Reservation&& o) noexcept {
            if (this != &o) {
                release();
                device_ = std::exchange(o.device_, nullptr);
                bytes_ = o.bytes_;
            }
            return *this;
        }
        ~Reservation() { release(); }

    private:
        void release() {
            if (device_) {
                device_->releaseMemory(bytes_);
                device_ = nullptr;
            }
        }
        DeviceContext* device_ = nullptr;
        std::uint64_t bytes_ = 0;
    };

    Reservation reservation_;
    VkMemoryPropertyFlags flags_ = 0;
    UniqueMemory memory_;
};

class Buffer {
public:
    static Result<Buffer> create(DeviceContext& device, VkDeviceSize size, VkBufferUsageFlags usage, MemoryUse use,
                                 std::string_view name);

    Buffer() = default;
    Buffer(Buffer&&) noexcept = default;
    Buffer& operator=(Buffer&&) noexcept = default;

    VkBuffer handle() const { return buffer_.get(); }
    VkDeviceSize size() const { return size_; }
    // The size of the VkBuffer: size() rounded up to whole 16-byte texels (see Recorder::texelView).
    VkDeviceSize allocatedSize() const { return allocatedSize_; }
    // Non-null when the memory is host-visible: persistently mapped for the life of the buffer.
    void* mapped() const { return mapped_; }
    bool hostCoherent() const { return coherent_; }
    explicit operator bool() const { return static_cast<bool>(buffer_); }

private:
    VkDeviceSize size_ = 0;
    VkDeviceSize allocatedSize_ = 0;
    void* mapped_ = nullptr;
    bool coherent_ = false;
    DeviceMemory memory_;
    UniqueBuffer buffer_;
};

// A view of bytes [offset, offset + range) of a buffer as `format` texels (debug-named `name`).
Result<UniqueBufferView> createBufferView(DeviceContext& device, VkBuffer buffer, VkDeviceSize offset,
                                          VkDeviceSize range, VkFormat format, std::string_view name);

// A whole buffer seen as 16-byte texels (VK_FORMAT_R32G32B32A32_UINT or _SFLOAT, which every Vulkan device
// can read as a uniform texel buffer). Kernels read weights this way where it is faster than storage-buffer
// loads: lavapipe fetches a 16-byte texel with one vector load per lane, but loads storage buffers lane by lane
// in a loop (about 2.8x the read bandwidth for uvec4 reads; see BENCHMARKS.md). The buffer needs kStorageUsage.
class TexelView {
public:
    // Whether `bytes` of 16-byte texels fit one view on this device (maxTexelBufferElements).
    static bool fits(const DeviceContext& device, VkDeviceSize bytes);
    // The view covers the whole allocation (Buffer::allocatedSize, whole texels), so any buffer vkface made
    // can be viewed, e.g. as the placeholder of a texel binding a kernel does not read.
    static Result<TexelView> create(DeviceContext& device, const Buffer& buffer, VkFormat format,
                                    std::string_view name);

    TexelView() = default;
    TexelView(TexelView&&) noexcept = default;
    TexelView& operator=(TexelView&&) noexcept = default;

    VkBufferView handle() const { return view_.get(); }
    VkBuffer buffer() const { return buffer_; }
    explicit operator bool() const { return static_cast<bool>(view_); }

private:
    VkBuffer buffer_ = VK_NULL_HANDLE;
    UniqueBufferView view_;
};

// One logical buffer held as chunks that each fit a storage-buffer binding. Chunk boundaries fall on
// multiples of `granularity` bytes, so an op can give each chunk whole rows (or whole column groups).
class SplitBuffer {
public:
    // maxChunkBytes 0 means the device's maxStorageBufferRange.
    static Result<SplitBuffer> create(DeviceContext& device, VkDeviceSize size, VkDeviceSize granularity,
                                      VkBufferUsageFlags usage, MemoryUse use, std::string_view name,
                                      VkDeviceSize maxChunkBytes = 0);

    std::size_t chunkCount() const { return chunks_.size(); }
    const Buffer& chunk(std::size_t i) const { return chunks_[i]; }
    // Byte offset of chunk i within the logical buffer.
    VkDeviceSize chunkOffset(std::size_t i) const { return offsets_[i]; }
    VkDeviceSize size() const { return size_; }

private:
    std::vector<Buffer> chunks_;
    std::vector<VkDeviceSize> offsets_;
    VkDeviceSize size_ = 0;
};

// Host → device and device → host copies. Both wait for the transfer; call them outside recorded work
// (before a graph runs, or after it finished). Writes go straight into host-visible coherent memory; other
// memory goes through a staging buffer.
Result<void> uploadBytes(DeviceContext& device, const Buffer& dst, VkDeviceSize dstOffset,
                         std::span<const std::byte> bytes);
Result<void> downloadBytes(DeviceContext& device, const Buffer& src, VkDeviceSize srcOffset, std::span<std::byte> out);
// Sets every 32-bit word of [offset, offset + size) to `word` (e.g. the bits of a quiet NaN, to poison outputs).
Result<void> fillWords(DeviceContext& device, const Buffer& dst, VkDeviceSize offset, VkDeviceSize size,
                       std::uint32_t word);

} // namespace vkface
