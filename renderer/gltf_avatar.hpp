// glTF 2.0 avatars with morph targets (tinygltf): .gltf with external or embedded buffers, and .glb.
//
// Every mesh instance of the default scene becomes part of one AvatarMesh, in world space (node transforms
// applied). Primitives that share their vertex accessors (as ICT-FaceKit's twelve do) share vertices.
// Targets come from POSITION and NORMAL morph targets, dense or sparse accessors, named by the mesh's
// `extras.targetNames`; targets of the same name in different meshes are one target. Materials contribute
// their base colour factor, roughness and double-sidedness (textures are not read). Normals are blended from
// NORMAL targets when every morphing primitive has them, and recomputed after deformation otherwise.
//
// A file that is not valid glTF, or that refers outside its buffers, is an Error naming what is wrong.
#pragma once

#include "core/result.hpp"
#include "renderer/avatar_mesh.hpp"

#include <filesystem>
#include <string>
#include <vector>

namespace vkface::renderer {

struct GltfLoadReport {
    std::vector<std::string> warnings; // things skipped (point or line primitives, textures) and tinygltf's notes
};

Result<AvatarMesh> loadGltfAvatar(const std::filesystem::path& path, GltfLoadReport* report = nullptr);

} // namespace vkface::renderer
