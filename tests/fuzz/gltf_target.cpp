#include "renderer/gltf_avatar.hpp"
#include "renderer/retarget.hpp"
#include "tests/fuzz/split.hpp"

#include <optional>
#include <string_view>

namespace vkface::fuzz {

bool loadGltf(Bytes data) {
    const std::vector<Bytes> parts = splitParts(data, 3);
    const bool binary = parts[0].size() >= 4 && std::memcmp(parts[0].data(), "glTF", 4) == 0;
    const std::filesystem::path folder = scratchFolder() / "gltf";
    std::filesystem::create_directories(folder);
    const std::filesystem::path model = folder / (binary ? "avatar.glb" : "avatar.gltf");
    std::filesystem::remove(folder / (binary ? "avatar.gltf" : "avatar.glb"));
    writeFile(model, parts[0]);
    writeFile(folder / "b.bin", parts.size() > 2 ? parts[2] : Bytes{});

    Result<renderer::AvatarMesh> mesh = renderer::loadGltfAvatar(model);
    std::optional<renderer::NameMapping> mapping;
    if (parts.size() > 1 && !parts[1].empty()) {
        Result<renderer::NameMapping> parsed = renderer::parseNameMapping(
            std::string_view(reinterpret_cast<const char*>(parts[1].data()), parts[1].size()), "mapping.json");
        if (!parsed) {
            VKFACE_CHECK(!parsed.error().message.empty());
            return false;
        }
        mapping = std::move(*parsed);
    }
    if (!mesh) {
        VKFACE_CHECK(!mesh.error().message.empty());
        return false;
    }
    Result<renderer::Retargeting> retargeting = renderer::retargetToRig(*mesh, mapping ? &*mapping : nullptr);
    if (!retargeting) {
        VKFACE_CHECK(!retargeting.error().message.empty());
        return false;
    }
    VKFACE_CHECK(retargeting->matrix.targetCount() == mesh->targets.size());
    VKFACE_CHECK(retargeting->matrix.rowStart.size() == mesh->targets.size() + 1);
    return true;
}

} // namespace vkface::fuzz
