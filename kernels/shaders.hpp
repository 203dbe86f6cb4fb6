// The SPIR-V of every kernel, compiled at build time and embedded in the library, found by file name:
// kernels/conv2d.comp is "conv2d"; its variants (kernels/CMakeLists.txt) "<name>_f16" and "<name>_plain".
#pragma once

#include <cstdint>
#include <span>
#include <string_view>

namespace vkface::kernels {

// Empty when there is no such kernel.
std::span<const std::uint32_t> findShader(std::string_view name);
std::span<const std::string_view> shaderNames();

} // namespace vkface::kernels
