// The deform passes against Eq. 1 on the host: f = b0 + Σ w_i (b_i − b0), with the retargeting in front and
// the normals after.
#include "renderer/gpu_avatar.hpp"
#include "rig/rig.hpp"
#include "tests/renderer/renderer_fixture.hpp"

#include <cmath>

namespace vkface::renderer {
namespace {

using testing::deformOnce;
using testing::randomMesh;
using testing::randomWeights;
using testing::referenceAvatar;

class DeformPasses : public vkface::testing::DeviceTest {};

// Largest distance between device positions and the double-precision reference.
double maxError(const std::vector<glm::vec3>& got, const std::vector<glm::dvec3>& want) {
    double worst = 0.0;
    for (std::size_t v = 0; v < want.size(); ++v) {
        const double e = glm::length(glm::dvec3(got[v]) - want[v]);
        worst = std::isfinite(e) ? std::max(worst, e) : INFINITY;
    }
    return worst;
}

TEST_F(DeformPasses, AllWeightsZeroIsTheNeutralFace) {
    const Avatar& avatar = referenceAvatar();
    auto gpu = GpuAvatar::create(device(), avatar.mesh, avatar.rig.matrix);
    ASSERT_TRUE(gpu) << gpu.error().message;
    auto out = deformOnce(device(), *gpu, std::vector<float>(rig::kShapeCount, 0.0f));
    ASSERT_TRUE(out) << out.error().message;
    for (std::size_t v = 0; v < avatar.mesh.vertexCount(); ++v) {
        ASSERT_EQ(out->positions[v], avatar.mesh.positions[v]) << "vertex " << v;
    }
}

TEST_F(DeformPasses, ReferenceHeadIsLinearInItsWeights) {
    const Avatar& avatar = referenceAvatar();
    auto gpu = GpuAvatar::create(device(), avatar.mesh, avatar.rig.matrix);
    ASSERT_TRUE(gpu) << gpu.error().message;
    for (std::uint32_t seed : {1u, 2u}) {
        const std::vector<float> w = randomWeights(rig::kShapeCount, seed);
        auto out = deformOnce(device(), *gpu, w);
        ASSERT_TRUE(out) << out.error().message;
        EXPECT_LT(maxError(out->positions, deformReference(avatar.mesh, w)), 1e-5) << "seed " << seed;
    }
}

TEST_F(DeformPasses, SparseTargetsOnAnOddGridMatchTheHost) {
    // 13 × 17 vertices, 7 targets each moving about a third of them, weights outside [0, 1] too.
    const AvatarMesh mesh = randomMesh(13, 17, 7, 0.3f, 5);
    auto gpu = GpuAvatar::create(device(), mesh, identityRetarget(7));
    ASSERT_TRUE(gpu) << gpu.error().message;
    const std::vector<float> w = randomWeights(7, 9, -1.5f, 2.0f);
    auto out = deformOnce(device(), *gpu, w);
    ASSERT_TRUE(out) << out.error().message;
    EXPECT_LT(maxError(out->positions, deformReference(mesh, w)), 1e-6);

    // Doubling the weights doubles the displacement (Eq. 1 is linear).
    std::vector<float> twice(w);
    for (float& v : twice) {
        v *= 2.0f;
    }
    auto doubled = deformOnce(device(), *gpu, twice);
    ASSERT_TRUE(doubled) << doubled.error().message;
    for (std::size_t v = 0; v < mesh.vertexCount(); ++v) {
        const glm::vec3 d1 = out->positions[v] - mesh.positions[v];
        const glm::vec3 d2 = doubled->positions[v] - mesh.positions[v];
        EXPECT_LT(glm::length(d2 - 2.0f * d1), 1e-6f) << "vertex " << v;
    }
}

TEST_F(DeformPasses, WeightsAreReadFromAnotherBufferAtAnElementOffset) {
    // As the networks' output is bound: batch item 2 of a [3 × 57] buffer, never copied to the host.
    const Avatar& avatar = referenceAvatar();
    auto gpu = GpuAvatar::create(device(), avatar.mesh, avatar.rig.matrix);
    ASSERT_TRUE(gpu) << gpu.error().message;
    const std::vector<float> batch = randomWeights(3 * rig::kShapeCount, 21);
    auto buffer = Buffer::create(device(), batch.size() * 4, kStorageUsage, MemoryUse::Device, "network output");
    ASSERT_TRUE(buffer) << buffer.error().message;
    ASSERT_TRUE(uploadBytes(device(), *buffer, 0, std::as_bytes(std::span(batch))));
    auto out = deformOnce(device(), *gpu, WeightSource{buffer->handle(), 2 * rig::kShapeCount});
    ASSERT_TRUE(out) << out.error().message;
    const std::vector<float> item2(batch.begin() + 2 * rig::kShapeCount, batch.end());
    EXPECT_LT(maxError(out->positions, deformReference(avatar.mesh, item2)), 1e-5);
}

TEST_F(DeformPasses, RetargetingMatrixAndBiasApplyOnTheDevice) {
    const AvatarMesh mesh = randomMesh(11, 9, 4, 0.5f, 3);
    RetargetMatrix m;
    m.inputCount = 3;
    // target 0 = 0.5 in0 + 0.25 in2; target 1 = in1; target 2 undriven, bias 0.75; target 3 = −in0 + 0.1.
    m.rowStart = {0, 2, 3, 3, 4};
    m.column = {0, 2, 1, 0};
    m.value = {0.5f, 0.25f, 1.0f, -1.0f};
    m.bias = {0.0f, 0.0f, 0.75f, 0.1f};
    auto gpu = GpuAvatar::create(device(), mesh, m);
    ASSERT_TRUE(gpu) << gpu.error().message;
    const std::vector<float> in = {0.8f, 0.3f, 0.6f};
    const std::vector<float> targets = m.apply(in);
    EXPECT_FLOAT_EQ(targets[0], 0.55f);
    EXPECT_FLOAT_EQ(targets[2], 0.75f);
    EXPECT_FLOAT_EQ(targets[3], -0.7f);
    auto out = deformOnce(device(), *gpu, in);
    ASSERT_TRUE(out) << out.error().message;
    EXPECT_LT(maxError(out->positions, deformReference(mesh, targets)), 1e-6);
}

TEST_F(DeformPasses, RecomputedNormalsFollowTheDeformedSurface) {
    const Avatar& avatar = referenceAvatar();
    auto gpu = GpuAvatar::create(device(), avatar.mesh, avatar.rig.matrix);
    ASSERT_TRUE(gpu) << gpu.error().message;
    std::vector<float> w(rig::kShapeCount, 0.0f);
    w[*rig::indexOf("jawOpen")] = 1.0f;
    w[*rig::indexOf("mouthSmileLeft")] = 0.7f;
    auto out = deformOnce(device(), *gpu, w);
    ASSERT_TRUE(out) << out.error().message;
    const std::vector<glm::vec3> want =
        computeNormals(avatar.mesh.indices, out->positions, buildAdjacency(avatar.mesh));
    std::size_t changed = 0;
    for (std::size_t v = 0; v < want.size(); ++v) {
        ASSERT_GT(glm::dot(out->normals[v], want[v]), 0.9999f) << "vertex " << v;
        ASSERT_NEAR(glm::length(out->normals[v]), 1.0f, 1e-4f);
        changed += glm::dot(want[v], avatar.mesh.normals[v]) < 0.99f ? 1 : 0;
    }
    EXPECT_GT(changed, 500u) << "opening the jaw should turn the normals of the chin and lips";
}

TEST_F(DeformPasses, BlendedNormalsAreTheNormalisedSum) {
    AvatarMesh mesh = randomMesh(9, 7, 3, 0.4f, 8);
    mesh.normalMode = NormalMode::Blend;
    for (std::size_t t = 0; t < mesh.targets.size(); ++t) {
        for (const SparseDelta& d : mesh.targets[t].positions) {
            mesh.targets[t].normals.push_back({d.vertex, glm::vec3(0.3f * float(t + 1), -0.2f, 0.0f)});
        }
    }
    auto gpu = GpuAvatar::create(device(), mesh, identityRetarget(3));
    ASSERT_TRUE(gpu) << gpu.error().message;
    const std::vector<float> w = {0.5f, 1.0f, 0.25f};
    auto out = deformOnce(device(), *gpu, w);
    ASSERT_TRUE(out) << out.error().message;
    std::vector<glm::vec3> want(mesh.normals);
    for (std::size_t t = 0; t < 3; ++t) {
        for (const SparseDelta& d : mesh.targets[t].normals) {
            want[d.vertex] += w[t] * d.delta;
        }
    }
    for (std::size_t v = 0; v < want.size(); ++v) {
        EXPECT_LT(glm::length(out->normals[v] - glm::normalize(want[v])), 1e-5f) << "vertex " << v;
    }
}

TEST_F(DeformPasses, AMeshThatBreaksItsInvariantsIsAnError) {
    AvatarMesh mesh = randomMesh(4, 4, 1, 1.0f, 2);
    mesh.indices.push_back(999);
    mesh.indices.push_back(0);
    mesh.indices.push_back(1);
    auto gpu = GpuAvatar::create(device(), mesh, identityRetarget(1));
    ASSERT_FALSE(gpu);
    EXPECT_NE(gpu.error().message.find("refers to vertex 999"), std::string::npos) << gpu.error().message;

    AvatarMesh unsorted = randomMesh(4, 4, 1, 1.0f, 2);
    std::swap(unsorted.targets[0].positions[0], unsorted.targets[0].positions[1]);
    auto bad = GpuAvatar::create(device(), unsorted, identityRetarget(1));
    ASSERT_FALSE(bad);
    EXPECT_NE(bad.error().message.find("not sorted"), std::string::npos) << bad.error().message;
}

} // namespace
} // namespace vkface::renderer
