// Shared pieces of the renderer's tests: the reference head built once per test binary, small meshes with
// random sparse targets, and running the deform passes once.
#pragma once

#include "renderer/avatar.hpp"
#include "renderer/gpu_avatar.hpp"
#include "renderer/offscreen.hpp"
#include "tests/support/device_fixture.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace vkface::renderer::testing {

// The default reference head and its retargeting, built on first use.
const Avatar& referenceAvatar();

// A w × h grid of vertices in the xy plane with `targets` random sparse targets (about `density` of the
// vertices moved by each), from a fixed seed.
AvatarMesh randomMesh(std::uint32_t w, std::uint32_t h, std::uint32_t targets, float density, std::uint32_t seed);

std::vector<float> randomWeights(std::size_t count, std::uint32_t seed, float lo = 0.0f, float hi = 1.0f);

// Runs retarget → deform → normals once with `weights` as input (the renderer's own host buffer), and returns
// the deformed positions and normals (xyz of each vec4).
struct Deformed {
    std::vector<glm::vec3> positions;
    std::vector<glm::vec3> normals;
};
Result<Deformed> deformOnce(DeviceContext& device, const GpuAvatar& gpu, std::span<const float> weights);
// The same, reading the weights from `source` (a buffer of the caller's).
Result<Deformed> deformOnce(DeviceContext& device, const GpuAvatar& gpu, WeightSource source);

// Renders the reference head (or `avatar`) with rig weights given by name.
using ShapeWeights = std::vector<std::pair<std::string, float>>;
Result<Image> renderShapes(DeviceContext& device, const Avatar& avatar, const ShapeWeights& shapes,
                           const ViewSpec& view, std::uint32_t width, std::uint32_t height);

// `../shared/assets/<relative>`, as tests see it from the repository root.
std::string assetPath(const std::string& relative);

} // namespace vkface::renderer::testing
