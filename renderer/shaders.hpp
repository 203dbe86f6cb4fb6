// The renderer's SPIR-V, compiled at build time from renderer/shaders/ and embedded, found by file name:
// deform.comp is "deform", mesh.vert is "mesh_vert", mesh.frag is "mesh_frag".
#pragma once

#include <cstdint>
#include <span>
#include <string_view>

namespace vkface::renderer::shaders {

// Empty when there is no such shader.
std::span<const std::uint32_t> findShader(std::string_view name);
std::span<const std::string_view> shaderNames();

} // namespace vkface::renderer::shaders
