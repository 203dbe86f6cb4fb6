// What a compute shader's SPIR-V declares to the host: its specialization constants (SpecId and type) and its
// descriptor bindings (set 0), read from the binary's decorations. ComputePipeline checks every PipelineDesc
// against it, so a host and a kernel that disagree fail at pipeline creation with the kernel's name.
#pragma once

#include "core/result.hpp"
#include "kernels/config.h"

#include <cstdint>
#include <map>
#include <span>
#include <string_view>

namespace vkface {

enum class BindingKind : std::uint32_t {
    StorageBuffer,      // a std430 buffer block
    UniformTexelBuffer, // a samplerBuffer / usamplerBuffer (BufferBinding::texel)
};
std::string_view bindingKindName(BindingKind kind);
std::string_view specTypeName(kernels::SpecType type);

struct ShaderInterface {
    std::map<std::uint32_t, kernels::SpecType> constants; // by SpecId
    std::map<std::uint32_t, BindingKind> bindings;        // by binding number, descriptor set 0
};

// `what` names the shader in errors. Bindings outside set 0, or of kinds the engine does not create (uniform
// buffers, images), are errors.
Result<ShaderInterface> reflectShader(std::span<const std::uint32_t> spirv, std::string_view what);

} // namespace vkface
