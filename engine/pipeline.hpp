// Compute pipelines: one per (kernel, specialization). A kernel's bindings are buffers 0..n-1 in one
// descriptor set (storage buffers, or uniform buffers where `uniformBindings` says), and its parameters one
// push-constant block (kernels/config.h). Every pipeline is created through the device's pipeline cache and carries a
// debug name.
#pragma once

#include "engine/device.hpp"
#include "engine/handle.hpp"

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace vkface {

struct PipelineDesc {
    std::string kernel;                   // kernels/<kernel>.comp
    std::vector<std::uint32_t> constants; // constant_id i takes constants[i] (4-byte values; floats as bits)
    std::uint32_t bindings = 0;           // buffers at bindings 0..bindings-1
    std::uint32_t pushBytes = 0;
    std::string name;                  // debug name; also the label in profiles
    std::uint32_t uniformBindings = 0; // bit i: binding i is a uniform buffer, else a storage buffer
    std::uint32_t texelBindings = 0;   // bit i: binding i is a uniform texel buffer (BufferBinding::texel)
};

class ComputePipeline {
public:
    // The kernel's SPIR-V comes from the embedded set (validated at build time).
    static Result<ComputePipeline> create(DeviceContext& device, const PipelineDesc& desc);
    // For SPIR-V from elsewhere: validated here first, so a bad binary is an Error, never a driver crash.
    static Result<ComputePipeline> createFromSpirv(DeviceContext& device, std::span<const std::uint32_t> spirv,
                                                   const PipelineDesc& desc);

    ComputePipeline() = default;
    ComputePipeline(ComputePipeline&&) noexcept = default;
    ComputePipeline& operator=(ComputePipeline&&) noexcept = default;

    VkPipeline pipeline() const { return pipeline_.get(); }
    VkPipelineLayout layout() const { return layout_.get(); }
    VkDescriptorSetLayout setLayout() const { return setLayout_.get(); }
    std::uint32_t bindings() const { return bindings_; }
    // Bit i set: binding i is a uniform buffer (read through the uniform path, which CPU drivers serve
    // with one load for all lanes); otherwise a storage buffer.
    std::uint32_t uniformBindings() const { return uniformBindings_; }
    std::uint32_t texelBindings() const { return texelBindings_; }
    VkDescriptorType descriptorType(std::uint32_t binding) const;
    std::uint32_t pushBytes() const { return pushBytes_; }
    const std::string& name() const { return name_; }

private:
    static Result<ComputePipeline> build(DeviceContext& device, std::span<const std::uint32_t> spirv,
                                         const PipelineDesc& desc);

    std::uint32_t bindings_ = 0;
    std::uint32_t uniformBindings_ = 0;
    std::uint32_t texelBindings_ = 0;
    std::uint32_t pushBytes_ = 0;
    std::string name_;
    UniqueDescriptorSetLayout setLayout_;
    UniquePipelineLayout layout_;
    UniquePipeline pipeline_;
};

// Checks a SPIR-V binary with SPIRV-Tools for the Vulkan 1.2 environment; the error quotes the validator.
Result<void> validateSpirv(std::span<const std::uint32_t> spirv, std::string_view what);

} // namespace vkface
