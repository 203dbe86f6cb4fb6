#include "engine/pipeline.hpp"

#include "kernels/shaders.hpp"

#include <fmt/format.h>
#include <map>
#include <spirv-tools/libspirv.hpp>

namespace vkface {

Result<void> validateSpirv(std::span<const std::uint32_t> spirv, std::string_view what) {
    constexpr std::uint32_t kMagic = 0x07230203u;
    if (spirv.size() < 5 || spirv[0] != kMagic) {
        return makeError(fmt::format("{} is not SPIR-V (wrong magic number or shorter than a header)", what));
    }
    spvtools::SpirvTools tools(SPV_ENV_VULKAN_1_2);
    std::string diagnostics;
    tools.SetMessageConsumer([&](spv_message_level_t, const char*, const spv_position_t& pos, const char* message) {
        if (diagnostics.empty()) {
            diagnostics = fmt::format("word {}: {}", pos.index, message);
        }
    });
    if (!tools.Validate(spirv.data(), spirv.size())) {
        return makeError(fmt::format("{} is not valid SPIR-V for Vulkan 1.2: {}", what,
                                     diagnostics.empty() ? "(no details)" : diagnostics));
    }
    return {};
}

Result<void> checkInterface(const ShaderInterface& shader, const PipelineDesc& desc) {
    const std::string kernel = fmt::format(
        "kernel '{}'{}", desc.kernel,
        desc.name.empty() || desc.name == desc.kernel ? std::string() : fmt::format(" (for '{}')", desc.name));
    std::map<std::uint32_t, const kernels::SpecValue*> given;
    for (const kernels::SpecValue& c : desc.constants) {
        // A constant the shader's code does not read may be gone from its SPIR-V (the optimizer removes it: the
        // subgroup switch of a kernel built without subgroups); the list it came from is the shader's own.
        auto declared = shader.constants.find(c.id);
        if (declared != shader.constants.end() && declared->second != c.type) {
            return makeError(fmt::format("{}: specialization constant {} ({}) is a {} in the shader; the host "
                                         "passes a {}",
                                         kernel, c.id, c.name, specTypeName(declared->second), specTypeName(c.type)));
        }
        if (!given.emplace(c.id, &c).second) {
            return makeError(fmt::format("{}: the host sets specialization constant {} twice ({} and {})", kernel, c.id,
                                         given[c.id]->name, c.name));
        }
    }
    for (const auto& [id, type] : shader.constants) {
        if (!given.count(id)) {
            return makeError(fmt::format("{}: the shader's specialization constant {} ({}) is not set by the host",
                                         kernel, id, specTypeName(type)));
        }
    }
    for (std::uint32_t b = 0; b < desc.bindings.size(); ++b) {
        auto declared = shader.bindings.find(b);
        if (declared == shader.bindings.end()) {
            return makeError(fmt::format("{}: the host declares binding {} ({}), which the shader does not have",
                                         kernel, b, bindingKindName(desc.bindings[b])));
        }
        if (declared->second != desc.bindings[b]) {
            return makeError(fmt::format("{}: binding {} is {} in the shader; the host declares {}", kernel, b,
                                         bindingKindName(declared->second), bindingKindName(desc.bindings[b])));
        }
    }
    for (const auto& [b, kind] : shader.bindings) {
        if (b >= desc.bindings.size()) {
            return makeError(fmt::format("{}: the shader's binding {} ({}) is missing from the host's {} bindings",
                                         kernel, b, bindingKindName(kind), desc.bindings.size()));
        }
    }
    return {};
}

Result<ComputePipeline> ComputePipeline::create(DeviceContext& device, const PipelineDesc& desc) {
    std::span<const std::uint32_t> spirv = kernels::findShader(desc.kernel);
    if (spirv.empty()) {
        return makeError(fmt::format("there is no kernel named '{}' in this build of vkface", desc.kernel));
    }
    return build(device, spirv, desc);
}

Result<ComputePipeline> ComputePipeline::createFromSpirv(DeviceContext& device, std::span<const std::uint32_t> spirv,
                                                         const PipelineDesc& desc) {
    VKFACE_TRY(validateSpirv(spirv, fmt::format("the shader for '{}'", desc.name)));
    return build(device, spirv, desc);
}

Result<ComputePipeline> ComputePipeline::build(DeviceContext& device, std::span<const std::uint32_t> spirv,
                                               const PipelineDesc& desc) {
    const VkDevice vk = device.device();
    VKFACE_CHECK(desc.pushBytes <= device.limits().maxPushConstantsSize);
    VKFACE_ASSIGN(const ShaderInterface shader, reflectShader(spirv, fmt::format("kernel '{}'", desc.kernel)));
    VKFACE_TRY(checkInterface(shader, desc));
    ComputePipeline out;
    out.bindings_ = desc.bindings;
    out.pushBytes_ = desc.pushBytes;
    out.name_ = desc.name.empty() ? desc.kernel : desc.name;

    std::vector<VkDescriptorSetLayoutBinding> bindings(desc.bindings.size());
    for (std::uint32_t i = 0; i < bindings.size(); ++i) {
        bindings[i] = {i, out.descriptorType(i), 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
    }
    VkDescriptorSetLayoutCreateInfo setInfo{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
    setInfo.bindingCount = static_cast<std::uint32_t>(bindings.size());
    setInfo.pBindings = bindings.data();
    VkDescriptorSetLayout setLayout = VK_NULL_HANDLE;
    VK_TRY(vkCreateDescriptorSetLayout(vk, &setInfo, nullptr, &setLayout),
           fmt::format("creating the descriptor set layout of '{}'", out.name_));
    out.setLayout_ = UniqueDescriptorSetLayout(vk, setLayout);
    device.setName(setLayout, VK_OBJECT_TYPE_DESCRIPTOR_SET_LAYOUT, out.name_);

    VkPushConstantRange push{VK_SHADER_STAGE_COMPUTE_BIT, 0, desc.pushBytes};
    VkPipelineLayoutCreateInfo layoutInfo{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
    layoutInfo.setLayoutCount = 1;
    layoutInfo.pSetLayouts = &setLayout;
    layoutInfo.pushConstantRangeCount = desc.pushBytes ? 1 : 0;
    layoutInfo.pPushConstantRanges = desc.pushBytes ? &push : nullptr;
    VkPipelineLayout layout = VK_NULL_HANDLE;
    VK_TRY(vkCreatePipelineLayout(vk, &layoutInfo, nullptr, &layout),
           fmt::format("creating the pipeline layout of '{}'", out.name_));
    out.layout_ = UniquePipelineLayout(vk, layout);
    device.setName(layout, VK_OBJECT_TYPE_PIPELINE_LAYOUT, out.name_);

    VkShaderModuleCreateInfo moduleInfo{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
    moduleInfo.codeSize = spirv.size_bytes();
    moduleInfo.pCode = spirv.data();
    VkShaderModule module = VK_NULL_HANDLE;
    VK_TRY(vkCreateShaderModule(vk, &moduleInfo, nullptr, &module),
           fmt::format("creating the shader module of '{}'", out.name_));
    UniqueShaderModule moduleOwner(vk, module);
    device.setName(module, VK_OBJECT_TYPE_SHADER_MODULE, out.name_);

    std::vector<VkSpecializationMapEntry> entries(desc.constants.size());
    std::vector<std::uint32_t> data(desc.constants.size());
    for (std::uint32_t i = 0; i < entries.size(); ++i) {
        entries[i] = {desc.constants[i].id, i * 4u, 4u};
        data[i] = desc.constants[i].bits;
    }
    VkSpecializationInfo spec{};
    spec.mapEntryCount = static_cast<std::uint32_t>(entries.size());
    spec.pMapEntries = entries.data();
    spec.dataSize = data.size() * 4;
    spec.pData = data.data();

    VkComputePipelineCreateInfo info{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
    info.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
    info.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
    info.stage.module = module;
    info.stage.pName = "main";
    info.stage.pSpecializationInfo = entries.empty() ? nullptr : &spec;
    info.layout = layout;
    VkPipeline pipeline = VK_NULL_HANDLE;
    VK_TRY(vkCreateComputePipelines(vk, device.pipelineCache(), 1, &info, nullptr, &pipeline),
           fmt::format("creating the compute pipeline '{}'", out.name_));
    out.pipeline_ = UniquePipeline(vk, pipeline);
    device.setName(pipeline, VK_OBJECT_TYPE_PIPELINE, out.name_);
    return out;
}

VkDescriptorType ComputePipeline::descriptorType(std::uint32_t binding) const {
    return bindings_[binding] == BindingKind::UniformTexelBuffer ? VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER
                                                                 : VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
}

} // namespace vkface
