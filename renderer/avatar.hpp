// Loading an avatar for rendering: the procedural reference head ("reference") or a glTF file, with its
// retargeting from the rig and the landmarks the cameras aim at.
#pragma once

#include "renderer/avatar_mesh.hpp"
#include "renderer/gltf_avatar.hpp"
#include "renderer/reference_head.hpp"
#include "renderer/retarget.hpp"

#include <filesystem>
#include <string>

namespace vkface::renderer {

struct AvatarOptions {
    Appearance appearance;             // for the reference head
    std::filesystem::path mappingFile; // for glTF avatars with other target names (retarget.hpp); may be empty
};

struct Avatar {
    AvatarMesh mesh;
    Retargeting rig;                   // rig weights → the avatar's targets
    std::vector<std::string> warnings; // from loading; the retargeting's missing shapes are in rig.report
};

// `spec` is "reference" or the path of a .gltf or .glb file.
Result<Avatar> loadAvatar(const std::string& spec, const AvatarOptions& options = {});

// Landmarks of an avatar without its own: each eye from the vertices its blink moves, the mouth from those the
// lip and jaw shapes move, weighted by how far they move. An object without those shapes is framed whole.
Landmarks estimateLandmarks(const AvatarMesh& mesh, const Retargeting& rig);

} // namespace vkface::renderer
