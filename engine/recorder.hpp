// Recording of kernel dispatches into a command buffer. Every dispatch of every op goes through
// Recorder::dispatch, which binds its buffers, pushes its parameters and, when a profiler is attached,
// brackets it with timestamps; with none attached it adds nothing.
//
// Descriptor sets come from a DescriptorArena that lives as long as the recorded command buffer (a graph
// records once and replays many times). Recording does not return errors call by call: the first failure
// (a descriptor pool that cannot grow) is kept and reported by finish().
#pragma once

#include "engine/pipeline.hpp"
#include "engine/tensor.hpp"

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace vkface {

class DescriptorArena {
public:
    static Result<DescriptorArena> create(DeviceContext& device, std::string_view name);
    DescriptorArena() = default;
    DescriptorArena(DescriptorArena&&) noexcept = default;
    DescriptorArena& operator=(DescriptorArena&&) noexcept = default;

    Result<VkDescriptorSet> allocate(VkDescriptorSetLayout layout);
    // Keeps a buffer view made while recording (Recorder::texelView) until reset().
    void keep(UniqueBufferView view) { views_.push_back(std::move(view)); }
    // Frees every set and view at once; only when no command buffer that uses them is pending.
    void reset();
    std::size_t setsAllocated() const { return allocated_; }

private:
    Result<void> grow();

    DeviceContext* device_ = nullptr;
    std::string name_;
    std::size_t allocated_ = 0;
    std::vector<UniqueDescriptorPool> pools_;
    std::vector<UniqueBufferView> views_;
};

struct BufferBinding {
    VkBuffer buffer = VK_NULL_HANDLE;
    VkDeviceSize offset = 0;
    VkDeviceSize range = VK_WHOLE_SIZE;
    VkBufferView texel = VK_NULL_HANDLE; // the view a texel-buffer binding reads (PipelineDesc::texelBindings)
};

inline BufferBinding bind(const Buffer& b) {
    return {b.handle(), 0, VK_WHOLE_SIZE, VK_NULL_HANDLE};
}
inline BufferBinding bind(const TexelView& t) {
    return {t.buffer(), 0, VK_WHOLE_SIZE, t.handle()};
}

// A tensor view bound by exactly the bytes it spans (the start rounded down to the device's storage-buffer
// offset alignment), with `view.offset` made relative to the binding. Kernels then touch only what their
// descriptors say, which is also what synchronization validation checks hazards against.
struct BoundView {
    BufferBinding binding;
    TensorView view;
};
BoundView bindView(const DeviceContext& device, const TensorView& v);
// Whether a float32 view of `floats` elements fits one R32 texel buffer on this device.
bool texelViewFits(const DeviceContext& device, std::uint64_t floats);
// How many items of `v`'s batch one texel view can span (all of them, but on a device with small texel
// buffers); at least 1, for kernels that only read through texels when one item fits.
std::uint32_t texelBatchRun(const DeviceContext& device, const TensorView& v);
// Whether `bytes` starting anywhere fit one R8 texel view on this device (Recorder::byteView).
bool byteViewFits(const DeviceContext& device, std::uint64_t bytes);

struct Groups {
    std::uint32_t x = 1, y = 1, z = 1;
};
// Workgroups for `items` work items at `perGroup` per workgroup, folded into y past VKFACE_MAX_GROUPS_X.
Groups groupsFor(std::uint64_t items, std::uint32_t perGroup, std::uint32_t z = 1);

// What a dispatch is, for profiles: its node name, shapes, and the op's own count of its work.
struct DispatchInfo {
    std::string label;  // the node or op name
    std::string kernel; // the kernel it runs
    std::string shapes; // "1x3x58x65 -> 1x32x53x60"
    std::uint64_t flops = 0;
    std::uint64_t bytes = 0; // bytes read and written by the kernel (its minimum traffic)
};

class DispatchObserver {
public:
    virtual ~DispatchObserver() = default;
    virtual void beforeDispatch(VkCommandBuffer cmd, const DispatchInfo& info) = 0;
    virtual void afterDispatch(VkCommandBuffer cmd, const DispatchInfo& info) = 0;
    // After each pipeline barrier the recorder records.
    virtual void afterBarrier(VkCommandBuffer) {}
};

class Recorder {
public:
    Recorder(DeviceContext& device, VkCommandBuffer cmd, DescriptorArena& arena, DispatchObserver* observer = nullptr)
        : device_(&device)
        , cmd_(cmd)
        , arena_(&arena)
        , observer_(observer) {}

    void dispatch(const ComputePipeline& pipeline, std::span<const BufferBinding> buffers,
                  std::span<const std::byte> push, Groups groups, const DispatchInfo& info);
    template <class Params>
    void dispatch(const ComputePipeline& pipeline, std::span<const BufferBinding> buffers, const Params& params,
                  Groups groups, const DispatchInfo& info) {
        dispatch(pipeline, buffers, std::as_bytes(std::span(&params, 1)), groups, info);
    }

    // A float32 tensor view read as an R32_SFLOAT uniform texel buffer (the binding's `texel`), for kernels that
    // fetch their input that way (CPU drivers gather texels in vectors). The view starts at the tensor's first
    // element rounded down to minTexelBufferOffsetAlignment; `view.offset` is relative to it. It lives as long
    // as this recording's descriptor sets. The tensor must fit (texelViewFits).
    // With `vec4`, an RGBA32F view instead: it starts 16-byte aligned and ends rounded up to whole texels, so
    // the buffer must extend that far (Buffer sizes are whole texels) and kernels must not use what lies past
    // the tensor.
    BoundView texelView(const TensorView& v, bool vec4 = false);

    // Bytes [begin, end) of `buffer` read as an R8_UINT uniform texel buffer (8-bit camera frames): the view
    // starts at `begin` rounded down to minTexelBufferOffsetAlignment, and `first` is the texel of `begin` in
    // it. It lives as long as this recording's descriptor sets. The bytes must fit (byteViewFits).
    // With `texelBytes` 4 or 16, an R32_UINT view of whole words or an RGBA32UI view of whole 16-byte texels
    // instead: it starts at a multiple of the texel (and of the alignment) and ends at `end` rounded up to a
    // whole texel, which the buffer must hold; `first` is then the byte offset of `begin` from the view's start.
    struct ByteView {
        BufferBinding binding;
        std::uint32_t first = 0;
    };
    ByteView byteView(VkBuffer buffer, VkDeviceSize begin, VkDeviceSize end, std::uint32_t texelBytes = 1);

    // Makes every earlier compute write visible to later compute reads and writes.
    void computeBarrier();
    // A general memory barrier, e.g. compute writes → vertex-shader reads for the renderer.
    void barrier(VkPipelineStageFlags srcStages, VkAccessFlags srcAccess, VkPipelineStageFlags dstStages,
                 VkAccessFlags dstAccess);

    VkCommandBuffer commandBuffer() const { return cmd_; }
    DeviceContext& device() const { return *device_; }
    std::size_t dispatchCount() const { return dispatches_; }
    std::size_t barrierCount() const { return barriers_; }
    // The first error met while recording, if any.
    Result<void> finish();
    // Records an error met by an op while recording (finish() reports the first one).
    void fail(Error error);

private:
    // Makes a `format` view of the binding's range, kept with this recording's descriptor sets, and sets
    // binding.texel (or records the error).
    void attachView(BufferBinding& binding, VkFormat format, std::string_view name);

    DeviceContext* device_;
    VkCommandBuffer cmd_;
    DescriptorArena* arena_;
    DispatchObserver* observer_;
    std::size_t dispatches_ = 0;
    std::size_t barriers_ = 0;
    std::optional<Error> error_;
};

} // namespace vkface
