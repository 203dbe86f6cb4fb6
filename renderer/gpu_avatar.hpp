// An avatar on the device, and the compute passes that deform it each frame:
//
//   retarget   target weights = bias + M · input weights          (retarget.comp)
//   deform     positions = b0 + Σ w_t (b_t − b0), sparse gather   (deform.comp)
//   normals    recomputed from the deformed triangles (face_normals.comp, then normals.comp), or blended
//              from NORMAL targets (blend_normals.comp)
//
// The input weights are read from any device buffer (WeightSource): the networks' output binds directly,
// with the element offset of the batch item to show, so the weights never visit the host. HostWeights is a
// buffer of the renderer's own for weights set from the host (a CSV file, a test).
//
// Thread safety: none; record() only reads the object, so one GpuAvatar may be recorded into several
// command buffers as long as their executions do not overlap (they write the same output buffers).
#pragma once

#include "engine/memory.hpp"
#include "engine/pipeline.hpp"
#include "engine/recorder.hpp"
#include "renderer/avatar_mesh.hpp"
#include "renderer/retarget.hpp"

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace vkface::renderer {

struct WeightSource {
    VkBuffer buffer = VK_NULL_HANDLE; // float32 weights, `inputCount` of them from `elementOffset`
    std::uint32_t elementOffset = 0;
};

// A host-visible buffer of input weights. set() writes it directly; the caller makes sure no submitted
// frame still reads it (offscreen rendering waits for each frame; the window keeps one per frame in flight).
class HostWeights {
public:
    static Result<HostWeights> create(DeviceContext& device, std::uint32_t count, std::string_view name);
    HostWeights() = default;

    void set(std::span<const float> weights);
    WeightSource source() const { return {buffer_.handle(), 0}; }
    std::uint32_t count() const { return count_; }

private:
    std::uint32_t count_ = 0;
    Buffer buffer_;
};

class GpuAvatar {
public:
    static Result<GpuAvatar> create(DeviceContext& device, const AvatarMesh& mesh, const RetargetMatrix& retarget);

    GpuAvatar() = default;
    GpuAvatar(GpuAvatar&&) noexcept = default;
    GpuAvatar& operator=(GpuAvatar&&) noexcept = default;

    // Records the three passes, then a barrier that makes their results visible to vertex input. Starts with a
    // barrier against earlier vertex reads and compute writes, so frames submitted one after another on the
    // device's queue never race on the output buffers.
    void record(Recorder& recorder, WeightSource weights) const;

    std::uint32_t inputCount() const { return inputCount_; }
    std::uint32_t targetCount() const { return targetCount_; }
    std::uint32_t vertexCount() const { return vertexCount_; }
    std::uint32_t indexCount() const { return indexCount_; }
    const std::vector<MeshPart>& parts() const { return parts_; }
    const std::string& name() const { return name_; }

    VkBuffer positionBuffer() const { return positions_.handle(); } // vec4 per vertex
    VkBuffer normalBuffer() const { return normals_.handle(); }     // vec4 per vertex
    VkBuffer materialBuffer() const { return materials_.handle(); } // VertexMaterial per vertex
    VkBuffer indexBuffer() const { return indices_.handle(); }      // uint32
    const Buffer& positions() const { return positions_; }
    const Buffer& normals() const { return normals_; }
    const Buffer& targetWeights() const { return targetWeights_; }

private:
    std::string name_;
    std::uint32_t inputCount_ = 0;
    std::uint32_t targetCount_ = 0;
    std::uint32_t vertexCount_ = 0;
    std::uint32_t indexCount_ = 0;
    NormalMode normalMode_ = NormalMode::Recompute;
    std::vector<MeshPart> parts_;

    ComputePipeline retargetPipeline_;
    ComputePipeline deformPipeline_;
    ComputePipeline faceNormalsPipeline_; // recompute mode only
    ComputePipeline normalsPipeline_;

    Buffer retargetRows_, retargetEntries_, retargetBias_, targetWeights_;
    Buffer base_, deltaRows_, deltas_;
    // Recompute: adjacency rows, adjacent triangles, face normals. Blend: rest normals, normal-delta rows and
    // entries.
    Buffer normalInputs_[3];
    Buffer indices_, materials_;
    Buffer positions_, normals_;
};

} // namespace vkface::renderer
