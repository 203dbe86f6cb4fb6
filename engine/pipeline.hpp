// Compute pipelines: one per (kernel, specialization). A kernel's bindings are 0..n-1 in one descriptor set
// (storage buffers or uniform texel buffers), its parameters one push-constant block and its specialization
// constants one list (kernels/config.h). The description is checked against the kernel's SPIR-V (its SpecIds,
// their types and its bindings: spirv_interface.hpp) before anything is created, and the error names the
// kernel. Every pipeline is created through the device's pipeline cache and carries a debug name.
#pragma once

#include "engine/device.hpp"
#include "engine/handle.hpp"
#include "engine/spirv_interface.hpp"

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace vkface {

struct PipelineDesc {
    std::string kernel;                        // kernels/<kernel>.comp
    std::vector<kernels::SpecValue> constants; // the kernel's constants struct's values() (kernels/config.h)
    std::vector<BindingKind> bindings;         // binding i's kind, for every binding the shader declares
    std::uint32_t pushBytes = 0;
    std::string name; // debug name; also the label in profiles
};

// `count` storage buffers at bindings 0..count-1: the bindings of most kernels.
inline std::vector<BindingKind> storageBindings(std::uint32_t count) {
    return std::vector<BindingKind>(count, BindingKind::StorageBuffer);
}

// Whether `desc` is what `shader` declares: every constant the shader has set once, with its type (constants
// the shader's SPIR-V lacks are allowed: the optimizer drops those its code does not read), and the same
// bindings. The error names the kernel and the first disagreement.
Result<void> checkInterface(const ShaderInterface& shader, const PipelineDesc& desc);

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
    std::uint32_t bindings() const { return static_cast<std::uint32_t>(bindings_.size()); }
    VkDescriptorType descriptorType(std::uint32_t binding) const;
    std::uint32_t pushBytes() const { return pushBytes_; }
    const std::string& name() const { return name_; }

private:
    static Result<ComputePipeline> build(DeviceContext& device, std::span<const std::uint32_t> spirv,
                                         const PipelineDesc& desc);

    std::vector<BindingKind> bindings_;
    std::uint32_t pushBytes_ = 0;
    std::string name_;
    UniqueDescriptorSetLayout setLayout_;
    UniquePipelineLayout layout_;
    UniquePipeline pipeline_;
};

// Checks a SPIR-V binary with SPIRV-Tools for the Vulkan 1.2 environment; the error quotes the validator.
Result<void> validateSpirv(std::span<const std::uint32_t> spirv, std::string_view what);

} // namespace vkface
