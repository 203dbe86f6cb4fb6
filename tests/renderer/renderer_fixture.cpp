#include "tests/renderer/renderer_fixture.hpp"

#include "rig/rig.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <random>

namespace vkface::renderer::testing {

const Avatar& referenceAvatar() {
    static const Avatar avatar = [] {
        Result<Avatar> a = loadAvatar("reference");
        VKFACE_CHECK_MSG(a.ok(), a.ok() ? "" : a.error().message.c_str());
        return std::move(a).value();
    }();
    return avatar;
}

AvatarMesh randomMesh(std::uint32_t w, std::uint32_t h, std::uint32_t targets, float density, std::uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    AvatarMesh mesh;
    mesh.name = "random grid";
    for (std::uint32_t y = 0; y < h; ++y) {
        for (std::uint32_t x = 0; x < w; ++x) {
            mesh.positions.emplace_back(0.01f * float(x), 0.01f * float(y), 0.002f * unit(rng));
        }
    }
    for (std::uint32_t y = 0; y + 1 < h; ++y) {
        for (std::uint32_t x = 0; x + 1 < w; ++x) {
            const std::uint32_t a = y * w + x;
            mesh.indices.insert(mesh.indices.end(), {a, a + 1, a + w + 1, a, a + w + 1, a + w});
        }
    }
    mesh.normals.assign(mesh.positions.size(), glm::vec3(0.0f, 0.0f, 1.0f));
    mesh.materials.resize(mesh.positions.size());
    for (std::uint32_t t = 0; t < targets; ++t) {
        MorphTarget target{"target " + std::to_string(t), {}, {}};
        for (std::uint32_t v = 0; v < mesh.positions.size(); ++v) {
            if (unit(rng) < density) {
                target.positions.push_back(
                    {v, 0.004f * glm::vec3(unit(rng) - 0.5f, unit(rng) - 0.5f, unit(rng) - 0.5f)});
            }
        }
        mesh.targets.push_back(std::move(target));
    }
    mesh.defaultWeights.assign(targets, 0.0f);
    mesh.landmarks.mouth = glm::vec3(0.005f * float(w), 0.003f * float(h), 0.0f);
    mesh.landmarks.leftEye = glm::vec3(0.007f * float(w), 0.007f * float(h), 0.0f);
    mesh.landmarks.rightEye = glm::vec3(0.003f * float(w), 0.007f * float(h), 0.0f);
    mesh.landmarks.headHeight = 0.01f * float(h);
    return mesh;
}

std::vector<float> randomWeights(std::size_t count, std::uint32_t seed, float lo, float hi) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> dist(lo, hi);
    std::vector<float> w(count);
    for (float& v : w) {
        v = dist(rng);
    }
    return w;
}

namespace {

Result<Deformed> runDeform(DeviceContext& device, const GpuAvatar& gpu, WeightSource source) {
    const VkDeviceSize bytes = VkDeviceSize(gpu.vertexCount()) * 16;
    // Poisoned first, so a vertex the passes never write shows as NaN.
    VKFACE_TRY(fillWords(device, gpu.positions(), 0, bytes, 0x7fc00000u));
    VKFACE_TRY(fillWords(device, gpu.normals(), 0, bytes, 0x7fc00000u));
    VKFACE_ASSIGN(DescriptorArena arena, DescriptorArena::create(device, "test deform"));
    Result<void> recorded;
    VKFACE_TRY(device.submitAndWait(
        [&](VkCommandBuffer cmd) {
            Recorder recorder(device, cmd, arena);
            gpu.record(recorder, source);
            recorded = recorder.finish();
        },
        "the test's deform passes"));
    VKFACE_TRY(recorded);
    std::vector<float> p(std::size_t(gpu.vertexCount()) * 4), n(p.size());
    VKFACE_TRY(downloadBytes(device, gpu.positions(), 0, std::as_writable_bytes(std::span(p))));
    VKFACE_TRY(downloadBytes(device, gpu.normals(), 0, std::as_writable_bytes(std::span(n))));
    Deformed out;
    for (std::size_t v = 0; v < gpu.vertexCount(); ++v) {
        out.positions.emplace_back(p[4 * v], p[4 * v + 1], p[4 * v + 2]);
        out.normals.emplace_back(n[4 * v], n[4 * v + 1], n[4 * v + 2]);
    }
    return out;
}

} // namespace

Result<Deformed> deformOnce(DeviceContext& device, const GpuAvatar& gpu, std::span<const float> weights) {
    VKFACE_ASSIGN(HostWeights host, HostWeights::create(device, gpu.inputCount(), "test weights"));
    host.set(weights);
    return runDeform(device, gpu, host.source());
}

Result<Deformed> deformOnce(DeviceContext& device, const GpuAvatar& gpu, WeightSource source) {
    return runDeform(device, gpu, source);
}

Result<Image> renderShapes(DeviceContext& device, const Avatar& avatar, const ShapeWeights& shapes,
                           const ViewSpec& view, std::uint32_t width, std::uint32_t height) {
    VKFACE_ASSIGN(GpuAvatar gpu, GpuAvatar::create(device, avatar.mesh, avatar.rig.matrix));
    VKFACE_ASSIGN(OffscreenRenderer renderer, OffscreenRenderer::create(device, gpu, width, height));
    std::vector<float> weights(rig::kShapeCount, 0.0f);
    for (const auto& [name, w] : shapes) {
        const std::optional<std::size_t> index = rig::indexOf(name);
        VKFACE_CHECK_MSG(index.has_value(), name.c_str());
        weights[*index] = w;
    }
    renderer.setWeights(weights);
    return renderer.render(frameSetup(view, avatar.mesh, width, height));
}

std::string assetPath(const std::string& relative) {
    return "../shared/assets/" + relative;
}

} // namespace vkface::renderer::testing
