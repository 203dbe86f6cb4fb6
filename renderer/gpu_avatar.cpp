#include "renderer/gpu_avatar.hpp"

#include "renderer/shaders.hpp"
#include "renderer/shaders/render_config.h"

#include <fmt/format.h>

#include <cstring>

namespace vkface::renderer {

namespace {

// One non-zero of the vertex-major delta matrix, as sparse.glsl's DeltaEntry.
struct DeltaEntry {
    std::uint32_t target;
    float dx, dy, dz;
};
static_assert(sizeof(DeltaEntry) == 16);

struct VertexMajor {
    std::vector<std::uint32_t> rowStart;
    std::vector<DeltaEntry> entries;
};

// The targets' (vertex, delta) lists transposed to one list per vertex, so the deform pass gathers.
VertexMajor transpose(const AvatarMesh& mesh, bool normals) {
    const std::size_t n = mesh.vertexCount();
    VertexMajor out;
    out.rowStart.assign(n + 1, 0);
    for (const MorphTarget& t : mesh.targets) {
        for (const SparseDelta& d : normals ? t.normals : t.positions) {
            ++out.rowStart[d.vertex + 1];
        }
    }
    for (std::size_t v = 0; v < n; ++v) {
        out.rowStart[v + 1] += out.rowStart[v];
    }
    out.entries.resize(out.rowStart[n]);
    std::vector<std::uint32_t> fill(out.rowStart.begin(), out.rowStart.end() - 1);
    for (std::uint32_t ti = 0; ti < mesh.targets.size(); ++ti) {
        const MorphTarget& t = mesh.targets[ti];
        for (const SparseDelta& d : normals ? t.normals : t.positions) {
            out.entries[fill[d.vertex]++] = {ti, d.delta.x, d.delta.y, d.delta.z};
        }
    }
    return out;
}

template <class T>
Result<Buffer> deviceBuffer(DeviceContext& device, std::span<const T> data, VkBufferUsageFlags usage,
                            std::string_view name) {
    // A binding may not be empty: an avatar without targets still gets a (never read) word.
    const VkDeviceSize bytes = std::max<VkDeviceSize>(data.size_bytes(), 16);
    VKFACE_ASSIGN(Buffer buffer, Buffer::create(device, bytes, usage | kStorageUsage, MemoryUse::Device, name));
    VKFACE_TRY(uploadBytes(device, buffer, 0, std::as_bytes(data)));
    return buffer;
}

template <class T>
Result<Buffer> deviceBuffer(DeviceContext& device, const std::vector<T>& data, VkBufferUsageFlags usage,
                            std::string_view name) {
    return deviceBuffer(device, std::span<const T>(data), usage, name);
}

std::vector<float> flatten(const std::vector<glm::vec3>& v) {
    std::vector<float> out;
    out.reserve(v.size() * 3);
    for (const glm::vec3& p : v) {
        out.insert(out.end(), {p.x, p.y, p.z});
    }
    return out;
}

Result<ComputePipeline> pipeline(DeviceContext& device, const char* shader, std::uint32_t bindings,
                                 std::uint32_t pushBytes, const std::string& avatar) {
    const std::span<const std::uint32_t> spirv = shaders::findShader(shader);
    VKFACE_CHECK_MSG(!spirv.empty(), shader);
    return ComputePipeline::createFromSpirv(device, spirv,
                                            {.kernel = shader,
                                             .bindings = std::vector(bindings, BindingKind::StorageBuffer),
                                             .pushBytes = pushBytes,
                                             .name = fmt::format("{} ({})", shader, avatar)});
}

} // namespace

Result<HostWeights> HostWeights::create(DeviceContext& device, std::uint32_t count, std::string_view name) {
    HostWeights out;
    out.count_ = count;
    // Host-visible on every device, and read where it lies: 57 floats a frame do not need a staging copy.
    VKFACE_ASSIGN(out.buffer_, Buffer::create(device, std::max<VkDeviceSize>(count * sizeof(float), 16),
                                              VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, MemoryUse::Upload, name));
    VKFACE_CHECK(out.buffer_.mapped() && out.buffer_.hostCoherent());
    std::memset(out.buffer_.mapped(), 0, out.buffer_.size());
    return out;
}

void HostWeights::set(std::span<const float> weights) {
    VKFACE_CHECK(weights.size() == count_);
    std::memcpy(buffer_.mapped(), weights.data(), weights.size_bytes());
}

Result<GpuAvatar> GpuAvatar::create(DeviceContext& device, const AvatarMesh& mesh, const RetargetMatrix& retarget) {
    VKFACE_TRY(validate(mesh));
    if (retarget.targetCount() != mesh.targets.size()) {
        return makeError(fmt::format("the retargeting of avatar '{}' has {} rows, but the avatar has {} targets",
                                     mesh.name, retarget.targetCount(), mesh.targets.size()));
    }
    GpuAvatar out;
    out.name_ = mesh.name;
    out.inputCount_ = retarget.inputCount;
    out.targetCount_ = retarget.targetCount();
    out.vertexCount_ = static_cast<std::uint32_t>(mesh.vertexCount());
    out.indexCount_ = static_cast<std::uint32_t>(mesh.indices.size());
    out.normalMode_ = mesh.normalMode;
    out.parts_ = mesh.parts;
    if (out.parts_.empty()) {
        out.parts_.push_back({mesh.name, 0, out.indexCount_, false});
    }
    const std::string& n = mesh.name;
    auto named = [&](const char* what) { return fmt::format("{}: {}", n, what); };

    std::vector<std::uint32_t> entryPairs;
    entryPairs.reserve(retarget.column.size() * 2);
    for (std::size_t k = 0; k < retarget.column.size(); ++k) {
        std::uint32_t bits;
        std::memcpy(&bits, &retarget.value[k], 4);
        entryPairs.insert(entryPairs.end(), {retarget.column[k], bits});
        VKFACE_CHECK(retarget.column[k] < retarget.inputCount);
    }
    VKFACE_ASSIGN(out.retargetRows_, deviceBuffer(device, retarget.rowStart, 0, named("retarget rows")));
    VKFACE_ASSIGN(out.retargetEntries_, deviceBuffer(device, entryPairs, 0, named("retarget entries")));
    VKFACE_ASSIGN(out.retargetBias_, deviceBuffer(device, retarget.bias, 0, named("retarget bias")));
    VKFACE_ASSIGN(out.targetWeights_,
                  Buffer::create(device, std::max<VkDeviceSize>(out.targetCount_ * sizeof(float), 16), kStorageUsage,
                                 MemoryUse::Device, named("target weights")));

    const std::uint32_t deformPush = sizeof(shaders::DeformParams);
    const VertexMajor deltas = transpose(mesh, false);
    VKFACE_ASSIGN(out.base_, deviceBuffer(device, flatten(mesh.positions), 0, named("neutral positions")));
    VKFACE_ASSIGN(out.deltaRows_, deviceBuffer(device, deltas.rowStart, 0, named("delta rows")));
    VKFACE_ASSIGN(out.deltas_, deviceBuffer(device, deltas.entries, 0, named("deltas")));

    if (mesh.normalMode == NormalMode::Recompute) {
        const Adjacency adjacency = buildAdjacency(mesh);
        VKFACE_ASSIGN(out.normalInputs_[2],
                      Buffer::create(device, std::max<VkDeviceSize>(mesh.triangleCount() * 16, 16), kStorageUsage,
                                     MemoryUse::Device, named("face normals")));
        VKFACE_ASSIGN(out.faceNormalsPipeline_, pipeline(device, "face_normals", 3, deformPush, n));
        VKFACE_ASSIGN(out.normalInputs_[0], deviceBuffer(device, adjacency.rowStart, 0, named("adjacency rows")));
        VKFACE_ASSIGN(out.normalInputs_[1], deviceBuffer(device, adjacency.triangles, 0, named("adjacency")));
    } else {
        const VertexMajor normalDeltas = transpose(mesh, true);
        VKFACE_ASSIGN(out.normalInputs_[0], deviceBuffer(device, flatten(mesh.normals), 0, named("rest normals")));
        VKFACE_ASSIGN(out.normalInputs_[1], deviceBuffer(device, normalDeltas.rowStart, 0, named("normal rows")));
        VKFACE_ASSIGN(out.normalInputs_[2], deviceBuffer(device, normalDeltas.entries, 0, named("normal deltas")));
    }
    VKFACE_ASSIGN(out.indices_, deviceBuffer(device, mesh.indices, VK_BUFFER_USAGE_INDEX_BUFFER_BIT, named("indices")));
    VKFACE_ASSIGN(out.materials_,
                  deviceBuffer(device, mesh.materials, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT, named("materials")));
    const VkDeviceSize vec4Bytes = VkDeviceSize(out.vertexCount_) * 16;
    VKFACE_ASSIGN(out.positions_, Buffer::create(device, vec4Bytes, kStorageUsage | VK_BUFFER_USAGE_VERTEX_BUFFER_BIT,
                                                 MemoryUse::Device, named("deformed positions")));
    VKFACE_ASSIGN(out.normals_, Buffer::create(device, vec4Bytes, kStorageUsage | VK_BUFFER_USAGE_VERTEX_BUFFER_BIT,
                                               MemoryUse::Device, named("deformed normals")));

    VKFACE_ASSIGN(out.retargetPipeline_, pipeline(device, "retarget", 5, sizeof(shaders::RetargetParams), n));
    VKFACE_ASSIGN(out.deformPipeline_, pipeline(device, "deform", 5, deformPush, n));
    const bool recompute = mesh.normalMode == NormalMode::Recompute;
    VKFACE_ASSIGN(out.normalsPipeline_,
                  pipeline(device, recompute ? "normals" : "blend_normals", recompute ? 4 : 5, deformPush, n));
    return out;
}

void GpuAvatar::record(Recorder& recorder, WeightSource weights) const {
    VKFACE_CHECK(weights.buffer != VK_NULL_HANDLE);
    // Earlier frames: their vertex fetches and compute writes finish before these passes overwrite the outputs.
    recorder.barrier(VK_PIPELINE_STAGE_VERTEX_INPUT_BIT | VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                     VK_ACCESS_VERTEX_ATTRIBUTE_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_SHADER_READ_BIT,
                     VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT);
    const std::uint64_t deltaCount = deltas_.size() / sizeof(DeltaEntry);
    if (targetCount_ > 0) {
        const shaders::RetargetParams params{targetCount_, inputCount_, weights.elementOffset};
        const BufferBinding buffers[] = {{weights.buffer, 0, VK_WHOLE_SIZE},
                                         bind(retargetRows_),
                                         bind(retargetEntries_),
                                         bind(retargetBias_),
                                         bind(targetWeights_)};
        recorder.dispatch(retargetPipeline_, buffers, params, groupsFor(targetCount_, VKFACE_WG_RETARGET),
                          {name_ + " retarget", "retarget", fmt::format("{} -> {}", inputCount_, targetCount_),
                           std::uint64_t(retargetEntries_.size() / 8) * 2, 0});
        recorder.computeBarrier();
    }
    const shaders::DeformParams params{vertexCount_};
    const Groups groups = groupsFor(vertexCount_, VKFACE_WG_DEFORM);
    {
        const BufferBinding buffers[] = {bind(targetWeights_), bind(base_), bind(deltaRows_), bind(deltas_),
                                         bind(positions_)};
        recorder.dispatch(deformPipeline_, buffers, params, groups,
                          {name_ + " deform", "deform", fmt::format("{} vertices", vertexCount_), deltaCount * 6,
                           deltaCount * 16 + std::uint64_t(vertexCount_) * 32});
    }
    if (normalMode_ == NormalMode::Recompute) {
        recorder.computeBarrier();
        const std::uint32_t triangles = indexCount_ / 3;
        const BufferBinding faceBuffers[] = {bind(positions_), bind(indices_), bind(normalInputs_[2])};
        recorder.dispatch(faceNormalsPipeline_, faceBuffers, shaders::DeformParams{triangles},
                          groupsFor(triangles, VKFACE_WG_DEFORM),
                          {name_ + " face normals", "face_normals", fmt::format("{} triangles", triangles), 0, 0});
        recorder.computeBarrier();
        const BufferBinding buffers[] = {bind(normalInputs_[2]), bind(normalInputs_[0]), bind(normalInputs_[1]),
                                         bind(normals_)};
        recorder.dispatch(normalsPipeline_, buffers, params, groups,
                          {name_ + " normals", "normals", fmt::format("{} vertices", vertexCount_), 0, 0});
    } else {
        const BufferBinding buffers[] = {bind(targetWeights_), bind(normalInputs_[0]), bind(normalInputs_[1]),
                                         bind(normalInputs_[2]), bind(normals_)};
        recorder.dispatch(normalsPipeline_, buffers, params, groups,
                          {name_ + " blend normals", "blend_normals", fmt::format("{} vertices", vertexCount_), 0, 0});
    }
    recorder.barrier(VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT,
                     VK_PIPELINE_STAGE_VERTEX_INPUT_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                     VK_ACCESS_VERTEX_ATTRIBUTE_READ_BIT | VK_ACCESS_TRANSFER_READ_BIT);
}

} // namespace vkface::renderer
