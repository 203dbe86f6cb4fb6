#include "renderer/gltf_avatar.hpp"

#include <fmt/format.h>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <tiny_gltf.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <tuple>

namespace vkface::renderer {

namespace {

// Textures are not drawn, so images are not decoded.
bool skipImage(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int, void*) {
    return true;
}

struct Source {
    const tinygltf::Model& model;
    std::string file;
};

// Counts and sizes come from the file, so each is checked against what an avatar can need before anything is
// allocated: a hostile accessor claiming billions of elements is an error, not an exhausted machine.
constexpr std::size_t kMaxElements = std::size_t(1) << 26;          // vertices, indices or sparse entries
constexpr std::uintmax_t kMaxBufferBytes = std::uintmax_t(1) << 31; // one external buffer file

Result<void> checkCount(const Source& src, std::size_t count, const std::string& what) {
    if (count > kMaxElements) {
        return makeError(fmt::format("{}: {} claims {} elements, more than the {} an avatar may have", src.file, what,
                                     count, kMaxElements));
    }
    return {};
}

// Buffer URIs are read only from the model's own folder (and data: URIs, which tinygltf decodes itself), as
// viewers of untrusted models do: "../../etc/passwd" or an absolute path is refused.
struct ConfinedFiles {
    std::filesystem::path folder; // canonical
};

std::optional<std::filesystem::path> confined(const ConfinedFiles& files, const std::string& path) {
    std::error_code ec;
    const std::filesystem::path resolved = std::filesystem::weakly_canonical(path, ec);
    if (ec) {
        return std::nullopt;
    }
    const auto [folderEnd, unused] =
        std::mismatch(files.folder.begin(), files.folder.end(), resolved.begin(), resolved.end());
    if (folderEnd != files.folder.end()) {
        return std::nullopt;
    }
    return resolved;
}

// A path outside the folder "exists", so that reading it is attempted and refused with the reason (and whether
// such a file exists is not told).
bool confinedExists(const std::string& path, void* user) {
    const auto resolved = confined(*static_cast<const ConfinedFiles*>(user), path);
    std::error_code ec;
    return !resolved || std::filesystem::is_regular_file(*resolved, ec);
}

// No '~' or shell expansion of names taken from the file.
std::string keepPath(const std::string& path, void*) {
    return path;
}

bool confinedRead(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user) {
    const ConfinedFiles& files = *static_cast<const ConfinedFiles*>(user);
    const auto resolved = confined(files, path);
    if (!resolved) {
        if (err) {
            *err += fmt::format("the file '{}' is outside the model's folder {}; a glTF file may only refer to files "
                                "beside it or below it\n",
                                path, files.folder.string());
        }
        return false;
    }
    std::error_code ec;
    const std::uintmax_t size = std::filesystem::file_size(*resolved, ec);
    if (ec || size > kMaxBufferBytes) {
        if (err) {
            *err += ec ? fmt::format("cannot read '{}': {}\n", path, ec.message())
                       : fmt::format("'{}' holds {} bytes, more than the {} a buffer may have\n", path, size,
                                     kMaxBufferBytes);
        }
        return false;
    }
    std::ifstream in(*resolved, std::ios::binary);
    out->resize(size);
    if (!in || !in.read(reinterpret_cast<char*>(out->data()), std::streamsize(size))) {
        if (err) {
            *err += fmt::format("cannot read '{}'\n", path);
        }
        return false;
    }
    return true;
}

bool refuseWrite(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
    if (err) {
        *err += "vkface does not write glTF files\n";
    }
    return false;
}

struct Strided {
    const unsigned char* data = nullptr;
    std::size_t stride = 0;
};

// The bytes of `count` elements of `elementBytes` each from a buffer view, `stride` apart (0: the view's
// byteStride, or packed); an Error if they fall outside the view or its buffer.
Result<Strided> viewBytes(const Source& src, int viewIndex, std::size_t offset, std::size_t count,
                          std::size_t elementBytes, std::size_t stride, const std::string& what) {
    const tinygltf::Model& m = src.model;
    if (viewIndex < 0 || std::size_t(viewIndex) >= m.bufferViews.size()) {
        return makeError(
            fmt::format("{}: {} refers to buffer view {}, which does not exist", src.file, what, viewIndex));
    }
    const tinygltf::BufferView& view = m.bufferViews[std::size_t(viewIndex)];
    if (view.buffer < 0 || std::size_t(view.buffer) >= m.buffers.size()) {
        return makeError(fmt::format("{}: buffer view {} refers to buffer {}, which does not exist", src.file,
                                     viewIndex, view.buffer));
    }
    if (stride == 0) {
        stride = view.byteStride ? view.byteStride : elementBytes;
    }
    const tinygltf::Buffer& buffer = m.buffers[std::size_t(view.buffer)];
    VKFACE_TRY(checkCount(src, count, what));
    std::size_t span = 0;
    const bool overflow = count != 0 && (__builtin_mul_overflow(stride, count - 1, &span) ||
                                         __builtin_add_overflow(span, elementBytes, &span));
    std::size_t end = 0;
    if (overflow || __builtin_add_overflow(offset, span, &end) || end > view.byteLength ||
        view.byteOffset > buffer.data.size() || view.byteLength > buffer.data.size() - view.byteOffset) {
        return makeError(fmt::format("{}: {} reads past the end of buffer view {} ({} bytes needed from offset {}, the "
                                     "view has {}; its buffer {} holds {})",
                                     src.file, what, viewIndex, span, offset, view.byteLength, view.buffer,
                                     buffer.data.size()));
    }
    return Strided{buffer.data.data() + view.byteOffset + offset, stride};
}

Result<const tinygltf::Accessor*> accessorAt(const Source& src, int index, const std::string& what) {
    if (index < 0 || std::size_t(index) >= src.model.accessors.size()) {
        return makeError(fmt::format("{}: {} refers to accessor {}, which does not exist", src.file, what, index));
    }
    return &src.model.accessors[std::size_t(index)];
}

Result<std::vector<std::uint32_t>> readIndexList(const Source& src, int viewIndex, std::size_t offset,
                                                 std::size_t count, int componentType, std::size_t stride,
                                                 const std::string& what) {
    std::size_t bytes = 0;
    switch (componentType) {
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
        bytes = 1;
        break;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
        bytes = 2;
        break;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
        bytes = 4;
        break;
    default:
        return makeError(
            fmt::format("{}: {} must hold unsigned integers (component type {})", src.file, what, componentType));
    }
    VKFACE_ASSIGN(const Strided data, viewBytes(src, viewIndex, offset, count, bytes, stride, what));
    std::vector<std::uint32_t> out(count);
    for (std::size_t i = 0; i < count; ++i) {
        const unsigned char* p = data.data + i * data.stride;
        if (bytes == 1) {
            out[i] = p[0];
        } else if (bytes == 2) {
            std::uint16_t v;
            std::memcpy(&v, p, 2);
            out[i] = v;
        } else {
            std::memcpy(&out[i], p, 4);
        }
    }
    return out;
}

// A float VEC3 accessor, dense or sparse (a sparse accessor without a buffer view starts from zeros).
Result<std::vector<glm::vec3>> readVec3(const Source& src, int index, const std::string& what) {
    VKFACE_ASSIGN(const tinygltf::Accessor* a, accessorAt(src, index, what));
    if (a->type != TINYGLTF_TYPE_VEC3 || a->componentType != TINYGLTF_COMPONENT_TYPE_FLOAT) {
        return makeError(fmt::format("{}: {} (accessor {}) must be VEC3 of FLOAT", src.file, what, index));
    }
    VKFACE_TRY(checkCount(src, a->count, fmt::format("{} (accessor {})", what, index)));
    std::vector<glm::vec3> out;
    if (a->bufferView >= 0) {
        VKFACE_ASSIGN(const Strided data, viewBytes(src, a->bufferView, a->byteOffset, a->count, 12, 0,
                                                    fmt::format("{} (accessor {})", what, index)));
        out.resize(a->count);
        for (std::size_t i = 0; i < a->count; ++i) {
            std::memcpy(&out[i], data.data + i * data.stride, 12);
        }
    }
    out.resize(a->count, glm::vec3(0.0f));
    if (a->sparse.isSparse) {
        const std::size_t n = std::size_t(std::max(a->sparse.count, 0));
        const std::string where = fmt::format("{} (sparse accessor {})", what, index);
        VKFACE_ASSIGN(std::vector<std::uint32_t> indices,
                      readIndexList(src, a->sparse.indices.bufferView, std::size_t(a->sparse.indices.byteOffset), n,
                                    a->sparse.indices.componentType, 0, where + " indices"));
        VKFACE_ASSIGN(const Strided values,
                      viewBytes(src, a->sparse.values.bufferView, std::size_t(a->sparse.values.byteOffset), n, 12, 12,
                                where + " values"));
        for (std::size_t i = 0; i < n; ++i) {
            if (indices[i] >= a->count) {
                return makeError(fmt::format("{}: {} sets element {}, but the accessor has {}", src.file, where,
                                             indices[i], a->count));
            }
            std::memcpy(&out[indices[i]], values.data + 12 * i, 12);
        }
    }
    return out;
}

Result<std::vector<std::uint32_t>> readIndices(const Source& src, int index, const std::string& what) {
    VKFACE_ASSIGN(const tinygltf::Accessor* a, accessorAt(src, index, what));
    if (a->type != TINYGLTF_TYPE_SCALAR || a->sparse.isSparse || a->bufferView < 0) {
        return makeError(fmt::format("{}: {} (accessor {}) must be a dense SCALAR accessor", src.file, what, index));
    }
    return readIndexList(src, a->bufferView, a->byteOffset, a->count, a->componentType, 0,
                         fmt::format("{} (accessor {})", what, index));
}

glm::dmat4 localTransform(const tinygltf::Node& node) {
    if (node.matrix.size() == 16) {
        glm::dmat4 m;
        for (int i = 0; i < 16; ++i) {
            m[i / 4][i % 4] = node.matrix[std::size_t(i)];
        }
        return m;
    }
    glm::dmat4 m(1.0);
    if (node.translation.size() == 3) {
        m = glm::translate(m, glm::dvec3(node.translation[0], node.translation[1], node.translation[2]));
    }
    if (node.rotation.size() == 4) {
        m = m * glm::mat4_cast(glm::dquat(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]));
    }
    if (node.scale.size() == 3) {
        m = glm::scale(m, glm::dvec3(node.scale[0], node.scale[1], node.scale[2]));
    }
    return m;
}

std::vector<std::string> targetNames(const tinygltf::Mesh& mesh, std::size_t count, std::size_t meshIndex,
                                     GltfLoadReport& report) {
    std::vector<std::string> names;
    if (mesh.extras.Has("targetNames") && mesh.extras.Get("targetNames").IsArray()) {
        const tinygltf::Value& list = mesh.extras.Get("targetNames");
        for (std::size_t i = 0; i < list.ArrayLen(); ++i) {
            names.push_back(list.Get(int(i)).IsString() ? list.Get(int(i)).Get<std::string>() : std::string());
        }
        if (names.size() != count) {
            report.warnings.push_back(fmt::format("mesh {} names {} targets but has {}; unnamed ones are numbered",
                                                  meshIndex, names.size(), count));
        }
    }
    names.resize(count);
    for (std::size_t i = 0; i < count; ++i) {
        if (names[i].empty()) {
            names[i] =
                fmt::format("{}/target {}", mesh.name.empty() ? fmt::format("mesh {}", meshIndex) : mesh.name, i);
        }
    }
    return names;
}

class Builder {
public:
    Builder(const Source& src, AvatarMesh& mesh, GltfLoadReport& report)
        : src_(src)
        , mesh_(mesh)
        , report_(report) {}

    Result<void> addNode(int nodeIndex, const glm::dmat4& parent, int depth) {
        const tinygltf::Model& m = src_.model;
        if (nodeIndex < 0 || std::size_t(nodeIndex) >= m.nodes.size() || depth > 64) {
            return makeError(fmt::format("{}: the scene refers to node {}, which does not exist (or nodes form a "
                                         "cycle)",
                                         src_.file, nodeIndex));
        }
        const tinygltf::Node& node = m.nodes[std::size_t(nodeIndex)];
        const glm::dmat4 world = parent * localTransform(node);
        if (node.mesh >= 0) {
            if (std::size_t(node.mesh) >= m.meshes.size()) {
                return makeError(fmt::format("{}: node {} refers to mesh {}, which does not exist", src_.file,
                                             nodeIndex, node.mesh));
            }
            VKFACE_TRY(addMesh(nodeIndex, std::size_t(node.mesh), world));
        }
        for (int child : node.children) {
            VKFACE_TRY(addNode(child, world, depth + 1));
        }
        return {};
    }

    bool allPrimitivesBlendNormals() const { return morphing_ > 0 && morphingWithNormals_ == morphing_; }
    const std::vector<bool>& hasNormals() const { return hasNormals_; }

private:
    Result<void> addMesh(int nodeIndex, std::size_t meshIndex, const glm::dmat4& world) {
        const tinygltf::Mesh& gm = src_.model.meshes[meshIndex];
        const glm::dmat3 linear(world);
        const glm::dmat3 normalMatrix = glm::transpose(glm::inverse(linear));
        const bool mirrored = glm::determinant(linear) < 0.0;
        const std::size_t targets = gm.primitives.empty() ? 0 : gm.primitives[0].targets.size();
        const std::vector<std::string> names = targetNames(gm, targets, meshIndex, report_);
        std::vector<std::size_t> globalTarget;
        for (std::size_t t = 0; t < targets; ++t) {
            std::optional<std::size_t> existing = mesh_.targetIndex(names[t]);
            if (!existing) {
                mesh_.targets.push_back({names[t], {}, {}});
                mesh_.defaultWeights.push_back(t < gm.weights.size() ? static_cast<float>(gm.weights[t]) : 0.0f);
                existing = mesh_.targets.size() - 1;
            }
            globalTarget.push_back(*existing);
        }

        for (std::size_t pi = 0; pi < gm.primitives.size(); ++pi) {
            const tinygltf::Primitive& prim = gm.primitives[pi];
            const std::string what = fmt::format("mesh {} primitive {}", meshIndex, pi);
            if (prim.targets.size() != targets) {
                return makeError(fmt::format("{}: {} has {} morph targets, but the mesh's first primitive has {} (glTF "
                                             "requires the same number)",
                                             src_.file, what, prim.targets.size(), targets));
            }
            if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
                prim.mode != TINYGLTF_MODE_TRIANGLE_FAN) {
                report_.warnings.push_back(fmt::format("{} draws points or lines (mode {}); skipped", what, prim.mode));
                continue;
            }
            const auto position = prim.attributes.find("POSITION");
            if (position == prim.attributes.end()) {
                return makeError(fmt::format("{}: {} has no POSITION attribute", src_.file, what));
            }
            const auto normal = prim.attributes.find("NORMAL");
            const int normalAccessor = normal == prim.attributes.end() ? -1 : normal->second;

            std::vector<int> targetAccessors;
            bool targetsHaveNormals = normalAccessor >= 0 && targets > 0;
            for (const auto& target : prim.targets) {
                const auto p = target.find("POSITION");
                const auto n = target.find("NORMAL");
                targetAccessors.push_back(p == target.end() ? -1 : p->second);
                targetAccessors.push_back(n == target.end() ? -1 : n->second);
                targetsHaveNormals = targetsHaveNormals && n != target.end();
            }
            if (targets > 0) {
                ++morphing_;
                morphingWithNormals_ += targetsHaveNormals ? 1 : 0;
            }

            const auto key = std::make_tuple(nodeIndex, position->second, normalAccessor, targetAccessors);
            auto block = blocks_.find(key);
            if (block == blocks_.end()) {
                VKFACE_ASSIGN(std::uint32_t base, addVertices(what, position->second, normalAccessor, prim,
                                                              globalTarget, world, linear, normalMatrix));
                block = blocks_.emplace(key, base).first;
            }
            const std::uint32_t base = block->second;
            const std::uint32_t count =
                static_cast<std::uint32_t>(src_.model.accessors[std::size_t(position->second)].count);

            std::vector<std::uint32_t> local;
            if (prim.indices >= 0) {
                VKFACE_ASSIGN(local, readIndices(src_, prim.indices, what + " indices"));
            } else {
                local.resize(count);
                for (std::uint32_t i = 0; i < count; ++i) {
                    local[i] = i;
                }
            }
            std::vector<std::uint32_t> tris;
            if (prim.mode == TINYGLTF_MODE_TRIANGLES) {
                tris = std::move(local);
                tris.resize(tris.size() / 3 * 3);
            } else {
                for (std::size_t i = 2; i < local.size(); ++i) {
                    if (prim.mode == TINYGLTF_MODE_TRIANGLE_FAN) {
                        tris.insert(tris.end(), {local[0], local[i - 1], local[i]});
                    } else if (i % 2 == 0) {
                        tris.insert(tris.end(), {local[i - 2], local[i - 1], local[i]});
                    } else {
                        tris.insert(tris.end(), {local[i - 1], local[i - 2], local[i]});
                    }
                }
            }
            VertexMaterial material;
            bool doubleSided = false;
            std::string materialName = "default";
            if (prim.material >= 0 && std::size_t(prim.material) < src_.model.materials.size()) {
                const tinygltf::Material& gmat = src_.model.materials[std::size_t(prim.material)];
                const auto& factor = gmat.pbrMetallicRoughness.baseColorFactor;
                const glm::vec3 albedo =
                    factor.size() >= 3 ? glm::vec3(factor[0], factor[1], factor[2]) : glm::vec3(1.0f);
                material.albedo = glm::vec4(albedo, static_cast<float>(gmat.pbrMetallicRoughness.roughnessFactor));
                material.extra =
                    glm::vec4(1.0f, 1.0f, 0.1f + 0.8f * glm::dot(albedo, glm::vec3(0.2126f, 0.7152f, 0.0722f)), 0.0f);
                doubleSided = gmat.doubleSided;
                materialName = gmat.name.empty() ? fmt::format("material {}", prim.material) : gmat.name;
                if (gmat.pbrMetallicRoughness.baseColorTexture.index >= 0) {
                    texturesIgnored_ = true;
                }
            }
            const std::uint32_t firstIndex = static_cast<std::uint32_t>(mesh_.indices.size());
            for (std::size_t t = 0; t + 2 < tris.size(); t += 3) {
                for (int c = 0; c < 3; ++c) {
                    if (tris[t + std::size_t(c)] >= count) {
                        return makeError(fmt::format("{}: {} index {} refers to vertex {}, but POSITION has {}",
                                                     src_.file, what, t + std::size_t(c), tris[t + std::size_t(c)],
                                                     count));
                    }
                }
                const std::uint32_t a = base + tris[t], b = base + tris[t + 1], c = base + tris[t + 2];
                mesh_.indices.insert(mesh_.indices.end(), {a, mirrored ? c : b, mirrored ? b : c});
                for (std::uint32_t v : {a, b, c}) {
                    if (!materialSet_[v]) {
                        mesh_.materials[v].albedo = material.albedo;
                        mesh_.materials[v].extra = material.extra;
                        materialSet_[v] = true;
                    }
                }
            }
            mesh_.parts.push_back({fmt::format("{} ({})", what, materialName), firstIndex,
                                   static_cast<std::uint32_t>(mesh_.indices.size()) - firstIndex, doubleSided});
        }
        if (texturesIgnored_ && !texturesReported_) {
            report_.warnings.push_back("textures are not drawn; materials show their base colour factor");
            texturesReported_ = true;
        }
        return {};
    }

    Result<std::uint32_t> addVertices(const std::string& what, int positionAccessor, int normalAccessor,
                                      const tinygltf::Primitive& prim, const std::vector<std::size_t>& globalTarget,
                                      const glm::dmat4& world, const glm::dmat3& linear,
                                      const glm::dmat3& normalMatrix) {
        VKFACE_ASSIGN(std::vector<glm::vec3> positions, readVec3(src_, positionAccessor, what + " POSITION"));
        std::vector<glm::vec3> normals;
        if (normalAccessor >= 0) {
            VKFACE_ASSIGN(normals, readVec3(src_, normalAccessor, what + " NORMAL"));
            if (normals.size() != positions.size()) {
                return makeError(fmt::format("{}: {} has {} normals for {} positions", src_.file, what, normals.size(),
                                             positions.size()));
            }
        }
        const std::uint32_t base = static_cast<std::uint32_t>(mesh_.positions.size());
        for (std::size_t i = 0; i < positions.size(); ++i) {
            mesh_.positions.push_back(glm::vec3(world * glm::dvec4(glm::dvec3(positions[i]), 1.0)));
            const glm::vec3 n = normals.empty() ? glm::vec3(0.0f) : glm::vec3(normalMatrix * glm::dvec3(normals[i]));
            const float len = glm::length(n);
            mesh_.normals.push_back(len > 0.0f ? n / len : glm::vec3(0.0f));
            hasNormals_.push_back(!normals.empty() && len > 0.0f);
            VertexMaterial m;
            m.rest = glm::vec4(mesh_.positions.back(), 0.0f);
            mesh_.materials.push_back(m);
            materialSet_.push_back(false);
        }
        for (std::size_t t = 0; t < prim.targets.size(); ++t) {
            MorphTarget& target = mesh_.targets[globalTarget[t]];
            for (const char* attribute : {"POSITION", "NORMAL"}) {
                const auto it = prim.targets[t].find(attribute);
                if (it == prim.targets[t].end()) {
                    continue;
                }
                const bool isPosition = attribute[0] == 'P';
                VKFACE_ASSIGN(std::vector<glm::vec3> deltas,
                              readVec3(src_, it->second, fmt::format("{} target {} {}", what, t, attribute)));
                if (deltas.size() != positions.size()) {
                    return makeError(fmt::format("{}: {} target {} has {} {} deltas for {} vertices", src_.file, what,
                                                 t, deltas.size(), attribute, positions.size()));
                }
                std::vector<SparseDelta>& out = isPosition ? target.positions : target.normals;
                for (std::size_t i = 0; i < deltas.size(); ++i) {
                    if (deltas[i] != glm::vec3(0.0f)) {
                        const glm::dvec3 d = (isPosition ? linear : normalMatrix) * glm::dvec3(deltas[i]);
                        out.push_back({base + static_cast<std::uint32_t>(i), glm::vec3(d)});
                    }
                }
            }
        }
        return base;
    }

    const Source& src_;
    AvatarMesh& mesh_;
    GltfLoadReport& report_;
    std::map<std::tuple<int, int, int, std::vector<int>>, std::uint32_t> blocks_;
    std::vector<bool> materialSet_;
    std::vector<bool> hasNormals_;
    std::size_t morphing_ = 0, morphingWithNormals_ = 0;
    bool texturesIgnored_ = false, texturesReported_ = false;
};

} // namespace

Result<AvatarMesh> loadGltfAvatar(const std::filesystem::path& path, GltfLoadReport* reportOut) {
    GltfLoadReport localReport;
    GltfLoadReport& report = reportOut ? *reportOut : localReport;
    const std::string file = path.string();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) {
        return makeError(
            fmt::format("the avatar file {} does not exist (give a .gltf or .glb file, or 'reference')", file));
    }
    tinygltf::TinyGLTF loader;
    loader.SetImageLoader(&skipImage, nullptr);
    ConfinedFiles files{std::filesystem::weakly_canonical(std::filesystem::absolute(path).parent_path(), ec)};
    loader.SetFsCallbacks({&confinedExists, &keepPath, &confinedRead, &refuseWrite, &files});
    tinygltf::Model model;
    std::string err, warn;
    std::string ext = path.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    const bool ok = ext == ".glb" ? loader.LoadBinaryFromFile(&model, &err, &warn, file)
                                  : loader.LoadASCIIFromFile(&model, &err, &warn, file);
    if (!warn.empty()) {
        report.warnings.push_back(warn);
    }
    if (!ok) {
        while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) {
            err.pop_back();
        }
        return makeError(fmt::format("{} is not a glTF 2.0 file vkface can read: {}", file,
                                     err.empty() ? "(tinygltf gave no reason)" : err));
    }

    AvatarMesh mesh;
    mesh.name = path.stem().string();
    const Source src{model, file};
    Builder builder(src, mesh, report);
    std::vector<int> roots;
    if (!model.scenes.empty()) {
        const int scene = model.defaultScene >= 0 ? model.defaultScene : 0;
        if (std::size_t(scene) >= model.scenes.size()) {
            return makeError(fmt::format("{}: the default scene {} does not exist", file, scene));
        }
        roots = model.scenes[std::size_t(scene)].nodes;
    } else {
        std::vector<bool> isChild(model.nodes.size(), false);
        for (const tinygltf::Node& n : model.nodes) {
            for (int c : n.children) {
                if (c >= 0 && std::size_t(c) < isChild.size()) {
                    isChild[std::size_t(c)] = true;
                }
            }
        }
        for (std::size_t i = 0; i < model.nodes.size(); ++i) {
            if (!isChild[i]) {
                roots.push_back(static_cast<int>(i));
            }
        }
    }
    for (int root : roots) {
        VKFACE_TRY(builder.addNode(root, glm::dmat4(1.0), 0));
    }
    if (mesh.indices.empty()) {
        return makeError(fmt::format("{} has no triangles in its scene to render", file));
    }
    for (MorphTarget& t : mesh.targets) {
        normalizeDeltas(t.positions);
        normalizeDeltas(t.normals);
    }
    mesh.normalMode = builder.allPrimitivesBlendNormals() ? NormalMode::Blend : NormalMode::Recompute;
    if (mesh.normalMode == NormalMode::Recompute) {
        for (MorphTarget& t : mesh.targets) {
            t.normals.clear();
        }
    }
    // Vertices without normals get area-weighted ones (used at rest when normals are blended).
    const std::vector<bool>& hasNormals = builder.hasNormals();
    if (std::find(hasNormals.begin(), hasNormals.end(), false) != hasNormals.end()) {
        const std::vector<glm::vec3> computed = computeNormals(mesh.indices, mesh.positions, buildAdjacency(mesh));
        for (std::size_t v = 0; v < mesh.normals.size(); ++v) {
            if (!hasNormals[v]) {
                mesh.normals[v] = computed[v];
            }
        }
    }
    VKFACE_TRY(validate(mesh));
    return mesh;
}

} // namespace vkface::renderer
