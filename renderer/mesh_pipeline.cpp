#include "renderer/mesh_pipeline.hpp"

#include "renderer/shaders.hpp"

#include <fmt/format.h>

#include <cstring>

namespace vkface::renderer {

namespace {

Result<UniqueShaderModule> shaderModule(DeviceContext& device, const char* name) {
    const std::span<const std::uint32_t> spirv = shaders::findShader(name);
    VKFACE_CHECK_MSG(!spirv.empty(), name);
    VkShaderModuleCreateInfo info{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
    info.codeSize = spirv.size_bytes();
    info.pCode = spirv.data();
    VkShaderModule module = VK_NULL_HANDLE;
    VK_TRY(vkCreateShaderModule(device.device(), &info, nullptr, &module),
           fmt::format("creating the shader module {}", name));
    device.setName(module, VK_OBJECT_TYPE_SHADER_MODULE, name);
    return UniqueShaderModule(device.device(), module);
}

Result<UniqueRenderPass> createRenderPass(DeviceContext& device, const RenderPassDesc& desc, std::string_view name) {
    VkAttachmentDescription attachments[2] = {};
    attachments[0].format = desc.colorFormat;
    attachments[0].samples = VK_SAMPLE_COUNT_1_BIT;
    attachments[0].loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
    attachments[0].storeOp = VK_ATTACHMENT_STORE_OP_STORE;
    attachments[0].stencilLoadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
    attachments[0].stencilStoreOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
    attachments[0].initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
    attachments[0].finalLayout = desc.finalLayout;
    attachments[1].format = desc.depthFormat;
    attachments[1].samples = VK_SAMPLE_COUNT_1_BIT;
    attachments[1].loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
    attachments[1].storeOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
    attachments[1].stencilLoadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
    attachments[1].stencilStoreOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
    attachments[1].initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
    attachments[1].finalLayout = VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL;

    VkAttachmentReference colorRef{0, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL};
    VkAttachmentReference depthRef{1, VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL};
    VkSubpassDescription subpass{};
    subpass.pipelineBindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS;
    subpass.colorAttachmentCount = 1;
    subpass.pColorAttachments = &colorRef;
    subpass.pDepthStencilAttachment = &depthRef;

    constexpr VkPipelineStageFlags kAttachmentStages = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT |
                                                       VK_PIPELINE_STAGE_EARLY_FRAGMENT_TESTS_BIT |
                                                       VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT;
    constexpr VkAccessFlags kAttachmentWrites =
        VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT | VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT;
    const bool present = desc.finalLayout == VK_IMAGE_LAYOUT_PRESENT_SRC_KHR;
    VkSubpassDependency dependencies[2] = {};
    // Earlier use of the attachments (the previous frame's pass, its readback, or the presentation engine,
    // whose acquire semaphore waits at colour output) finishes before this pass clears them.
    dependencies[0].srcSubpass = VK_SUBPASS_EXTERNAL;
    dependencies[0].dstSubpass = 0;
    dependencies[0].srcStageMask = kAttachmentStages | VK_PIPELINE_STAGE_TRANSFER_BIT;
    dependencies[0].srcAccessMask = kAttachmentWrites | VK_ACCESS_TRANSFER_READ_BIT;
    dependencies[0].dstStageMask = kAttachmentStages;
    dependencies[0].dstAccessMask =
        kAttachmentWrites | VK_ACCESS_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_READ_BIT;
    dependencies[1].srcSubpass = 0;
    dependencies[1].dstSubpass = VK_SUBPASS_EXTERNAL;
    dependencies[1].srcStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT;
    dependencies[1].srcAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT;
    dependencies[1].dstStageMask = present ? VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT : VK_PIPELINE_STAGE_TRANSFER_BIT;
    dependencies[1].dstAccessMask = present ? 0 : VK_ACCESS_TRANSFER_READ_BIT;

    VkRenderPassCreateInfo info{VK_STRUCTURE_TYPE_RENDER_PASS_CREATE_INFO};
    info.attachmentCount = 2;
    info.pAttachments = attachments;
    info.subpassCount = 1;
    info.pSubpasses = &subpass;
    info.dependencyCount = 2;
    info.pDependencies = dependencies;
    VkRenderPass pass = VK_NULL_HANDLE;
    VK_TRY(vkCreateRenderPass(device.device(), &info, nullptr, &pass), fmt::format("creating render pass '{}'", name));
    device.setName(pass, VK_OBJECT_TYPE_RENDER_PASS, name);
    return UniqueRenderPass(device.device(), pass);
}

Result<UniquePipeline> createPipeline(DeviceContext& device, VkRenderPass pass, VkPipelineLayout layout,
                                      VkShaderModule vert, VkShaderModule frag, VkCullModeFlags cull,
                                      const std::string& name) {
    VkPipelineShaderStageCreateInfo stages[2] = {{VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO},
                                                 {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO}};
    stages[0].stage = VK_SHADER_STAGE_VERTEX_BIT;
    stages[0].module = vert;
    stages[0].pName = "main";
    stages[1].stage = VK_SHADER_STAGE_FRAGMENT_BIT;
    stages[1].module = frag;
    stages[1].pName = "main";

    const VkVertexInputBindingDescription bindings[] = {
        {0, 16, VK_VERTEX_INPUT_RATE_VERTEX},
        {1, 16, VK_VERTEX_INPUT_RATE_VERTEX},
        {2, sizeof(VertexMaterial), VK_VERTEX_INPUT_RATE_VERTEX},
    };
    const VkVertexInputAttributeDescription attributes[] = {
        {0, 0, VK_FORMAT_R32G32B32A32_SFLOAT, 0},
        {1, 1, VK_FORMAT_R32G32B32A32_SFLOAT, 0},
        {2, 2, VK_FORMAT_R32G32B32A32_SFLOAT, offsetof(VertexMaterial, albedo)},
        {3, 2, VK_FORMAT_R32G32B32A32_SFLOAT, offsetof(VertexMaterial, rest)},
        {4, 2, VK_FORMAT_R32G32B32A32_SFLOAT, offsetof(VertexMaterial, extra)},
    };
    VkPipelineVertexInputStateCreateInfo vertexInput{VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO};
    vertexInput.vertexBindingDescriptionCount = 3;
    vertexInput.pVertexBindingDescriptions = bindings;
    vertexInput.vertexAttributeDescriptionCount = 5;
    vertexInput.pVertexAttributeDescriptions = attributes;

    VkPipelineInputAssemblyStateCreateInfo assembly{VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO};
    assembly.topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST;
    VkPipelineViewportStateCreateInfo viewport{VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO};
    viewport.viewportCount = 1;
    viewport.scissorCount = 1;
    VkPipelineRasterizationStateCreateInfo raster{VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO};
    raster.polygonMode = VK_POLYGON_MODE_FILL;
    raster.cullMode = cull;
    // The viewport's y is flipped in the projection (scene.cpp), so counter-clockwise stays front-facing.
    raster.frontFace = VK_FRONT_FACE_COUNTER_CLOCKWISE;
    raster.lineWidth = 1.0f;
    VkPipelineMultisampleStateCreateInfo multisample{VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO};
    multisample.rasterizationSamples = VK_SAMPLE_COUNT_1_BIT;
    VkPipelineDepthStencilStateCreateInfo depth{VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO};
    depth.depthTestEnable = VK_TRUE;
    depth.depthWriteEnable = VK_TRUE;
    depth.depthCompareOp = VK_COMPARE_OP_LESS;
    VkPipelineColorBlendAttachmentState blendAttachment{};
    blendAttachment.colorWriteMask =
        VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT | VK_COLOR_COMPONENT_B_BIT | VK_COLOR_COMPONENT_A_BIT;
    VkPipelineColorBlendStateCreateInfo blend{VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO};
    blend.attachmentCount = 1;
    blend.pAttachments = &blendAttachment;
    const VkDynamicState dynamicStates[] = {VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR};
    VkPipelineDynamicStateCreateInfo dynamic{VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO};
    dynamic.dynamicStateCount = 2;
    dynamic.pDynamicStates = dynamicStates;

    VkGraphicsPipelineCreateInfo info{VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO};
    info.stageCount = 2;
    info.pStages = stages;
    info.pVertexInputState = &vertexInput;
    info.pInputAssemblyState = &assembly;
    info.pViewportState = &viewport;
    info.pRasterizationState = &raster;
    info.pMultisampleState = &multisample;
    info.pDepthStencilState = &depth;
    info.pColorBlendState = &blend;
    info.pDynamicState = &dynamic;
    info.layout = layout;
    info.renderPass = pass;
    VkPipeline pipeline = VK_NULL_HANDLE;
    VK_TRY(vkCreateGraphicsPipelines(device.device(), device.pipelineCache(), 1, &info, nullptr, &pipeline),
           fmt::format("creating the graphics pipeline '{}'", name));
    device.setName(pipeline, VK_OBJECT_TYPE_PIPELINE, name);
    return UniquePipeline(device.device(), pipeline);
}

} // namespace

Result<VkFormat> chooseDepthFormat(const DeviceContext& device) {
    for (VkFormat format : {VK_FORMAT_D32_SFLOAT, VK_FORMAT_D24_UNORM_S8_UINT, VK_FORMAT_D16_UNORM}) {
        VkFormatProperties props;
        vkGetPhysicalDeviceFormatProperties(device.physicalDevice(), format, &props);
        if (props.optimalTilingFeatures & VK_FORMAT_FEATURE_DEPTH_STENCIL_ATTACHMENT_BIT) {
            return format;
        }
    }
    return makeError(fmt::format("the device '{}' offers no depth format to render with; pick another device with "
                                 "--device",
                                 device.info().name),
                     VK_ERROR_FORMAT_NOT_SUPPORTED);
}

Result<MeshPipeline> MeshPipeline::create(DeviceContext& device, const RenderPassDesc& desc, std::string_view name) {
    const VkDevice vk = device.device();
    MeshPipeline out;
    out.desc_ = desc;
    VKFACE_ASSIGN(out.renderPass_, createRenderPass(device, desc, name));

    VkDescriptorSetLayoutBinding binding{0, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1,
                                         VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, nullptr};
    VkDescriptorSetLayoutCreateInfo setInfo{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
    setInfo.bindingCount = 1;
    setInfo.pBindings = &binding;
    VkDescriptorSetLayout setLayout = VK_NULL_HANDLE;
    VK_TRY(vkCreateDescriptorSetLayout(vk, &setInfo, nullptr, &setLayout),
           fmt::format("creating the descriptor set layout of '{}'", name));
    out.setLayout_ = UniqueDescriptorSetLayout(vk, setLayout);

    const VkPushConstantRange pushRange{VK_SHADER_STAGE_VERTEX_BIT, 0, sizeof(shaders::MeshParams)};
    VkPipelineLayoutCreateInfo layoutInfo{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
    layoutInfo.setLayoutCount = 1;
    layoutInfo.pSetLayouts = &setLayout;
    layoutInfo.pushConstantRangeCount = 1;
    layoutInfo.pPushConstantRanges = &pushRange;
    VkPipelineLayout layout = VK_NULL_HANDLE;
    VK_TRY(vkCreatePipelineLayout(vk, &layoutInfo, nullptr, &layout),
           fmt::format("creating the pipeline layout of '{}'", name));
    out.layout_ = UniquePipelineLayout(vk, layout);
    device.setName(layout, VK_OBJECT_TYPE_PIPELINE_LAYOUT, name);

    VKFACE_ASSIGN(UniqueShaderModule vert, shaderModule(device, "mesh_vert"));
    VKFACE_ASSIGN(UniqueShaderModule frag, shaderModule(device, "mesh_frag"));
    const std::string base(name);
    VKFACE_ASSIGN(out.culled_, createPipeline(device, out.renderPass(), layout, vert.get(), frag.get(),
                                              VK_CULL_MODE_BACK_BIT, base + " (culled)"));
    VKFACE_ASSIGN(out.doubleSided_, createPipeline(device, out.renderPass(), layout, vert.get(), frag.get(),
                                                   VK_CULL_MODE_NONE, base + " (double-sided)"));
    return out;
}

void MeshPipeline::recordDraw(VkCommandBuffer cmd, VkFramebuffer framebuffer, VkExtent2D extent, const glm::vec3& clear,
                              const GpuAvatar& avatar, VkDescriptorSet frameSet) const {
    VkClearValue clears[2] = {};
    clears[0].color = {{clear.r, clear.g, clear.b, 1.0f}};
    clears[1].depthStencil = {1.0f, 0};
    VkRenderPassBeginInfo begin{VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO};
    begin.renderPass = renderPass_.get();
    begin.framebuffer = framebuffer;
    begin.renderArea = {{0, 0}, extent};
    begin.clearValueCount = 2;
    begin.pClearValues = clears;
    vkCmdBeginRenderPass(cmd, &begin, VK_SUBPASS_CONTENTS_INLINE);

    const VkViewport viewport{0.0f, 0.0f, float(extent.width), float(extent.height), 0.0f, 1.0f};
    const VkRect2D scissor{{0, 0}, extent};
    vkCmdSetViewport(cmd, 0, 1, &viewport);
    vkCmdSetScissor(cmd, 0, 1, &scissor);
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, layout_.get(), 0, 1, &frameSet, 0, nullptr);
    const VkBuffer vertexBuffers[] = {avatar.positionBuffer(), avatar.normalBuffer(), avatar.materialBuffer()};
    const VkDeviceSize offsets[] = {0, 0, 0};
    vkCmdBindVertexBuffers(cmd, 0, 3, vertexBuffers, offsets);
    vkCmdBindIndexBuffer(cmd, avatar.indexBuffer(), 0, VK_INDEX_TYPE_UINT32);
    VkPipeline bound = VK_NULL_HANDLE;
    for (const MeshPart& part : avatar.parts()) {
        const VkPipeline pipeline = part.doubleSided ? doubleSided_.get() : culled_.get();
        if (pipeline != bound) {
            vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pipeline);
            bound = pipeline;
        }
        const shaders::MeshParams params{part.eyeball > 0 ? 1u : part.eyeball < 0 ? 2u : 0u};
        vkCmdPushConstants(cmd, layout_.get(), VK_SHADER_STAGE_VERTEX_BIT, 0, sizeof(params), &params);
        vkCmdDrawIndexed(cmd, part.indexCount, 1, part.firstIndex, 0, 0);
    }
    vkCmdEndRenderPass(cmd);
}

Result<FrameUniformBuffer> FrameUniformBuffer::create(DeviceContext& device, const MeshPipeline& pipeline,
                                                      std::string_view name) {
    FrameUniformBuffer out;
    VKFACE_ASSIGN(out.buffer_, Buffer::create(device, sizeof(shaders::FrameUniforms),
                                              VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT, MemoryUse::Upload, name));
    VKFACE_CHECK(out.buffer_.mapped() && out.buffer_.hostCoherent());
    std::memset(out.buffer_.mapped(), 0, sizeof(shaders::FrameUniforms));

    VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1};
    VkDescriptorPoolCreateInfo poolInfo{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
    poolInfo.maxSets = 1;
    poolInfo.poolSizeCount = 1;
    poolInfo.pPoolSizes = &size;
    VkDescriptorPool pool = VK_NULL_HANDLE;
    VK_TRY(vkCreateDescriptorPool(device.device(), &poolInfo, nullptr, &pool),
           fmt::format("creating the descriptor pool of '{}'", name));
    out.pool_ = UniqueDescriptorPool(device.device(), pool);

    const VkDescriptorSetLayout layout = pipeline.setLayout();
    VkDescriptorSetAllocateInfo alloc{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
    alloc.descriptorPool = pool;
    alloc.descriptorSetCount = 1;
    alloc.pSetLayouts = &layout;
    VK_TRY(vkAllocateDescriptorSets(device.device(), &alloc, &out.set_),
           fmt::format("allocating the descriptor set of '{}'", name));
    VkDescriptorBufferInfo bufferInfo{out.buffer_.handle(), 0, sizeof(shaders::FrameUniforms)};
    VkWriteDescriptorSet write{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    write.dstSet = out.set_;
    write.dstBinding = 0;
    write.descriptorCount = 1;
    write.descriptorType = VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER;
    write.pBufferInfo = &bufferInfo;
    vkUpdateDescriptorSets(device.device(), 1, &write, 0, nullptr);
    return out;
}

void FrameUniformBuffer::write(const shaders::FrameUniforms& uniforms) {
    std::memcpy(buffer_.mapped(), &uniforms, sizeof(uniforms));
}

} // namespace vkface::renderer
