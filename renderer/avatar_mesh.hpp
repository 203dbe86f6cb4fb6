// An avatar's geometry on the host: the neutral mesh b0, per-vertex material, and sparse blendshape targets
// (b_i − b0 stored as (vertex, delta) lists, so memory and deform cost grow with the non-zero deltas, not
// with targets × vertices). Both the procedural reference head and the glTF loader produce one; GpuAvatar
// (gpu_avatar.hpp) puts it on the device.
//
// Units: metres, Y up, the avatar facing +Z; left and right are the avatar's own (+X is its left).
#pragma once

#include "core/result.hpp"

#include <glm/glm.hpp>

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace vkface::renderer {

// Per-vertex material, laid out as the vertex shader reads it (renderer/shaders/mesh.vert, binding 2).
struct VertexMaterial {
    glm::vec4 albedo{0.6f, 0.6f, 0.6f, 0.5f}; // linear rgb, a roughness
    glm::vec4 rest{0.0f};                     // neutral position, w facial-hair mask in [0, 1]
    glm::vec4 extra{1.0f, 1.0f, 0.6f, 0.0f};  // x ambient occlusion, y specular scale, z infrared reflectance,
                                              // w diffuse wrap (soft light on skin)
};
static_assert(sizeof(VertexMaterial) == 48);

struct SparseDelta {
    std::uint32_t vertex = 0;
    glm::vec3 delta{0.0f};
};

struct MorphTarget {
    std::string name;
    std::vector<SparseDelta> positions; // sorted by vertex, each vertex once, no zero deltas
    std::vector<SparseDelta> normals;   // the same, for avatars that blend normals (NormalMode::Blend)
};

enum class NormalMode {
    Recompute, // normals from the deformed triangles (the reference head; glTF without NORMAL targets)
    Blend,     // rest normals plus weighted normal deltas, normalised (glTF with NORMAL targets)
};

struct MeshPart {
    std::string name;
    std::uint32_t firstIndex = 0;
    std::uint32_t indexCount = 0;
    bool doubleSided = false;
    // +1 the left eyeball, -1 the right: a rigid part the view's gaze turns about Landmarks' eyeball centre
    // (scene.hpp); 0 for everything else.
    std::int8_t eyeball = 0;
};

// Where the cameras look. The reference head knows its own; for a glTF avatar they are estimated from its
// targets (the mouth from the mouth shapes' deltas, each eye from its blink) or given in a mapping file.
struct Landmarks {
    glm::vec3 mouth{0.0f};   // centre of the lips, on their surface
    glm::vec3 leftEye{0.0f}; // centre of the left eye's opening, on the surface
    glm::vec3 rightEye{0.0f};
    glm::vec3 pivot{0.0f};                           // where the head turns about (top of the neck)
    glm::vec3 leftEyeball{0.0f}, rightEyeball{0.0f}; // the eyeballs' centres, where gaze turns them
    float headHeight = 0.25f;                        // chin to crown, for framing the front view
};

struct AvatarMesh {
    std::string name;
    std::vector<glm::vec3> positions; // the neutral face b0
    std::vector<glm::vec3> normals;   // unit rest normals
    std::vector<VertexMaterial> materials;
    std::vector<std::uint32_t> indices; // triangle list, counter-clockwise seen from the front side
    std::vector<MeshPart> parts;
    std::vector<MorphTarget> targets;
    std::vector<float> defaultWeights; // one per target (glTF mesh.weights); used for targets no input drives
    NormalMode normalMode = NormalMode::Recompute;
    Landmarks landmarks;
    glm::vec3 facialHairColor{0.03f, 0.02f, 0.015f}; // linear; the density is VertexMaterial::rest.w

    std::size_t vertexCount() const { return positions.size(); }
    std::size_t triangleCount() const { return indices.size() / 3; }
    std::size_t nonZeroDeltas() const;
    std::optional<std::size_t> targetIndex(std::string_view targetName) const;
};

// Checks what the device passes rely on (sizes agree, indices and deltas in range and sorted, finite
// values); the Error names the first violation.
Result<void> validate(const AvatarMesh& mesh);

// Sorts a target's deltas by vertex, merges repeated vertices and drops zero deltas.
void normalizeDeltas(std::vector<SparseDelta>& deltas);

// Eq. 1 on the host in double precision: b0 + Σ_t w_t (b_t − b0), for tests and benchmarks to check against.
std::vector<glm::dvec3> deformReference(const AvatarMesh& mesh, std::span<const float> targetWeights);

// Vertex → triangles adjacency for recomputing normals. A vertex also gathers the triangles of the vertices
// welded to it (the same position and, where rest normals exist, the same normal), so a texture seam does
// not show as a crease while a hard edge (a cube's) stays hard.
struct Adjacency {
    std::vector<std::uint32_t> rowStart; // vertexCount + 1
    std::vector<std::uint32_t> triangles;
};
Adjacency buildAdjacency(const AvatarMesh& mesh);

// Area-weighted vertex normals of `positions` over `adjacency` (the host twin of normals.comp).
std::vector<glm::vec3> computeNormals(std::span<const std::uint32_t> indices, std::span<const glm::vec3> positions,
                                      const Adjacency& adjacency);

struct Bounds {
    glm::vec3 min{0.0f};
    glm::vec3 max{0.0f};
};
Bounds bounds(std::span<const glm::vec3> positions);

} // namespace vkface::renderer
