#include "renderer/avatar_mesh.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

namespace vkface::renderer {

namespace {

bool finite(const glm::vec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

Result<void> validateDeltas(const std::vector<SparseDelta>& deltas, std::size_t vertexCount, const std::string& what) {
    for (std::size_t k = 0; k < deltas.size(); ++k) {
        const SparseDelta& d = deltas[k];
        if (d.vertex >= vertexCount) {
            return makeError(fmt::format("{}: delta {} is for vertex {}, but the mesh has {} vertices", what, k,
                                         d.vertex, vertexCount));
        }
        if (k > 0 && deltas[k - 1].vertex >= d.vertex) {
            return makeError(fmt::format("{}: deltas are not sorted by vertex (vertex {} after {})", what, d.vertex,
                                         deltas[k - 1].vertex));
        }
        if (!finite(d.delta)) {
            return makeError(fmt::format("{}: the delta of vertex {} is not finite", what, d.vertex));
        }
    }
    return {};
}

struct PositionKey {
    std::int64_t x, y, z;
    bool operator==(const PositionKey&) const = default;
};

struct PositionKeyHash {
    std::size_t operator()(const PositionKey& k) const {
        std::uint64_t h = static_cast<std::uint64_t>(k.x) * 0x9e3779b97f4a7c15ull;
        h ^= static_cast<std::uint64_t>(k.y) * 0xc2b2ae3d27d4eb4full + (h << 6) + (h >> 2);
        h ^= static_cast<std::uint64_t>(k.z) * 0x165667b19e3779f9ull + (h << 6) + (h >> 2);
        return static_cast<std::size_t>(h);
    }
};

PositionKey keyOf(const glm::vec3& p) {
    // A micrometre grid: vertices split along a seam have bit-identical positions.
    return {std::llround(static_cast<double>(p.x) * 1e6), std::llround(static_cast<double>(p.y) * 1e6),
            std::llround(static_cast<double>(p.z) * 1e6)};
}

} // namespace

std::size_t AvatarMesh::nonZeroDeltas() const {
    std::size_t n = 0;
    for (const MorphTarget& t : targets) {
        n += t.positions.size();
    }
    return n;
}

std::optional<std::size_t> AvatarMesh::targetIndex(std::string_view targetName) const {
    for (std::size_t i = 0; i < targets.size(); ++i) {
        if (targets[i].name == targetName) {
            return i;
        }
    }
    return std::nullopt;
}

Result<void> validate(const AvatarMesh& mesh) {
    const std::size_t n = mesh.positions.size();
    const std::string& name = mesh.name;
    if (n == 0 || mesh.indices.empty()) {
        return makeError(fmt::format("avatar '{}' has no triangles", name));
    }
    if (n > std::numeric_limits<std::uint32_t>::max() / 4) {
        return makeError(fmt::format("avatar '{}' has {} vertices, more than the renderer supports", name, n));
    }
    if (mesh.normals.size() != n || mesh.materials.size() != n) {
        return makeError(fmt::format("avatar '{}': {} positions but {} normals and {} materials", name, n,
                                     mesh.normals.size(), mesh.materials.size()));
    }
    if (mesh.indices.size() % 3 != 0) {
        return makeError(
            fmt::format("avatar '{}': {} indices is not a whole number of triangles", name, mesh.indices.size()));
    }
    for (std::size_t i = 0; i < mesh.indices.size(); ++i) {
        if (mesh.indices[i] >= n) {
            return makeError(fmt::format("avatar '{}': index {} refers to vertex {}, but there are {} vertices", name,
                                         i, mesh.indices[i], n));
        }
    }
    for (std::size_t v = 0; v < n; ++v) {
        if (!finite(mesh.positions[v]) || !finite(mesh.normals[v])) {
            return makeError(
                fmt::format("avatar '{}': vertex {} has a position or normal that is not finite", name, v));
        }
    }
    for (const MeshPart& part : mesh.parts) {
        if (std::uint64_t(part.firstIndex) + part.indexCount > mesh.indices.size() || part.indexCount % 3 != 0) {
            return makeError(fmt::format("avatar '{}': part '{}' covers indices outside the mesh", name, part.name));
        }
    }
    if (mesh.defaultWeights.size() != mesh.targets.size()) {
        return makeError(fmt::format("avatar '{}': {} targets but {} default weights", name, mesh.targets.size(),
                                     mesh.defaultWeights.size()));
    }
    for (const MorphTarget& t : mesh.targets) {
        VKFACE_TRY(validateDeltas(t.positions, n, fmt::format("avatar '{}', target '{}'", name, t.name)));
        VKFACE_TRY(validateDeltas(t.normals, n, fmt::format("avatar '{}', target '{}' (normals)", name, t.name)));
    }
    return {};
}

void normalizeDeltas(std::vector<SparseDelta>& deltas) {
    std::stable_sort(deltas.begin(), deltas.end(),
                     [](const SparseDelta& a, const SparseDelta& b) { return a.vertex < b.vertex; });
    std::vector<SparseDelta> out;
    out.reserve(deltas.size());
    for (const SparseDelta& d : deltas) {
        if (!out.empty() && out.back().vertex == d.vertex) {
            out.back().delta += d.delta;
        } else {
            out.push_back(d);
        }
    }
    std::erase_if(out, [](const SparseDelta& d) { return d.delta == glm::vec3(0.0f); });
    deltas = std::move(out);
}

std::vector<glm::dvec3> deformReference(const AvatarMesh& mesh, std::span<const float> targetWeights) {
    VKFACE_CHECK(targetWeights.size() == mesh.targets.size());
    std::vector<glm::dvec3> out(mesh.positions.begin(), mesh.positions.end());
    for (std::size_t t = 0; t < mesh.targets.size(); ++t) {
        const double w = targetWeights[t];
        for (const SparseDelta& d : mesh.targets[t].positions) {
            out[d.vertex] += w * glm::dvec3(d.delta);
        }
    }
    return out;
}

Adjacency buildAdjacency(const AvatarMesh& mesh) {
    const std::size_t n = mesh.positions.size();
    const std::size_t triangles = mesh.indices.size() / 3;

    // Weld classes: vertices at the same position whose rest normals agree share one class.
    std::vector<std::uint32_t> weldClass(n);
    {
        std::unordered_map<PositionKey, std::vector<std::uint32_t>, PositionKeyHash> byPosition;
        byPosition.reserve(n);
        for (std::uint32_t v = 0; v < n; ++v) {
            byPosition[keyOf(mesh.positions[v])].push_back(v);
        }
        for (std::uint32_t v = 0; v < n; ++v) {
            weldClass[v] = v;
        }
        for (auto& [key, members] : byPosition) {
            for (std::size_t i = 1; i < members.size(); ++i) {
                for (std::size_t j = 0; j < i; ++j) {
                    const std::uint32_t a = members[i];
                    const std::uint32_t b = members[j];
                    if (weldClass[b] == b && glm::dot(mesh.normals[a], mesh.normals[b]) > 0.95f) {
                        weldClass[a] = b;
                        break;
                    }
                }
            }
        }
    }

    // Triangles per weld class, then each vertex takes its class's list.
    std::vector<std::uint32_t> classCount(n + 1, 0);
    for (std::size_t t = 0; t < triangles; ++t) {
        for (int c = 0; c < 3; ++c) {
            ++classCount[weldClass[mesh.indices[3 * t + c]] + 1];
        }
    }
    std::vector<std::uint32_t> classStart(n + 1, 0);
    for (std::size_t v = 0; v < n; ++v) {
        classStart[v + 1] = classStart[v] + classCount[v + 1];
    }
    std::vector<std::uint32_t> classTriangles(classStart[n]);
    std::vector<std::uint32_t> fill(classStart.begin(), classStart.end() - 1);
    for (std::size_t t = 0; t < triangles; ++t) {
        for (int c = 0; c < 3; ++c) {
            classTriangles[fill[weldClass[mesh.indices[3 * t + c]]]++] = static_cast<std::uint32_t>(t);
        }
    }

    Adjacency out;
    out.rowStart.resize(n + 1, 0);
    for (std::size_t v = 0; v < n; ++v) {
        const std::uint32_t c = weldClass[v];
        out.rowStart[v + 1] = out.rowStart[v] + (classStart[c + 1] - classStart[c]);
    }
    out.triangles.resize(out.rowStart[n]);
    for (std::size_t v = 0; v < n; ++v) {
        const std::uint32_t c = weldClass[v];
        std::copy(classTriangles.begin() + classStart[c], classTriangles.begin() + classStart[c + 1],
                  out.triangles.begin() + out.rowStart[v]);
    }
    return out;
}

std::vector<glm::vec3> computeNormals(std::span<const std::uint32_t> indices, std::span<const glm::vec3> positions,
                                      const Adjacency& adjacency) {
    std::vector<glm::vec3> out(positions.size());
    for (std::size_t v = 0; v < positions.size(); ++v) {
        glm::dvec3 n(0.0);
        for (std::uint32_t k = adjacency.rowStart[v]; k < adjacency.rowStart[v + 1]; ++k) {
            const std::uint32_t t = adjacency.triangles[k];
            const glm::dvec3 a = positions[indices[3 * t]];
            const glm::dvec3 b = positions[indices[3 * t + 1]];
            const glm::dvec3 c = positions[indices[3 * t + 2]];
            n += glm::cross(b - a, c - a);
        }
        const double len = glm::length(n);
        out[v] = len > 1e-20 ? glm::vec3(n / len) : glm::vec3(0.0f, 0.0f, 1.0f);
    }
    return out;
}

Bounds bounds(std::span<const glm::vec3> positions) {
    Bounds b;
    if (positions.empty()) {
        return b;
    }
    b.min = b.max = positions[0];
    for (const glm::vec3& p : positions) {
        b.min = glm::min(b.min, p);
        b.max = glm::max(b.max, p);
    }
    return b;
}

} // namespace vkface::renderer
