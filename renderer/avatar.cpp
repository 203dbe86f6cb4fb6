#include "renderer/avatar.hpp"

#include "rig/rig.hpp"

#include <fmt/format.h>

#include <algorithm>

namespace vkface::renderer {

namespace {

// The centre of the vertices moved by the targets that `shapes` drive, weighted by the squared length of
// their deltas; nullopt when no such target moves anything.
std::optional<glm::vec3> movedCentre(const AvatarMesh& mesh, const Retargeting& rig,
                                     std::initializer_list<std::string_view> shapes) {
    glm::dvec3 sum(0.0);
    double weight = 0.0;
    const RetargetMatrix& m = rig.matrix;
    for (std::uint32_t t = 0; t < m.targetCount(); ++t) {
        bool driven = false;
        for (std::uint32_t k = m.rowStart[t]; k < m.rowStart[t + 1]; ++k) {
            for (std::string_view s : shapes) {
                driven = driven || rig::shapes()[m.column[k]].name == s;
            }
        }
        if (!driven) {
            continue;
        }
        for (const SparseDelta& d : mesh.targets[t].positions) {
            const double w = glm::dot(glm::dvec3(d.delta), glm::dvec3(d.delta));
            sum += w * glm::dvec3(mesh.positions[d.vertex]);
            weight += w;
        }
    }
    if (weight <= 0.0) {
        return std::nullopt;
    }
    return glm::vec3(sum / weight);
}

} // namespace

Landmarks estimateLandmarks(const AvatarMesh& mesh, const Retargeting& rig) {
    const Bounds b = bounds(mesh.positions);
    const glm::vec3 size = b.max - b.min;
    const glm::vec3 centre = 0.5f * (b.min + b.max);
    const std::optional<glm::vec3> mouth =
        movedCentre(mesh, rig, {"mouthPucker", "mouthFunnel", "mouthRollLower", "mouthRollUpper", "jawOpen"});
    const std::optional<glm::vec3> left = movedCentre(mesh, rig, {"eyeBlinkLeft"});
    const std::optional<glm::vec3> right = movedCentre(mesh, rig, {"eyeBlinkRight"});
    Landmarks l;
    if (!mouth || !left || !right) {
        // Not a face the rig knows: frame the whole object, looking at its middle.
        l.mouth = l.leftEye = l.rightEye = l.pivot = centre;
        l.headHeight = std::max({size.x, size.y, size.z, 1e-3f}) * 1.8f;
        return l;
    }
    l.mouth = *mouth;
    l.leftEye = *left;
    l.rightEye = *right;
    const float eyeY = 0.5f * (l.leftEye.y + l.rightEye.y);
    const float chin = l.mouth.y - 0.6f * (eyeY - l.mouth.y);
    l.headHeight = std::clamp(b.max.y - chin, 0.5f * (eyeY - chin), size.y);
    l.pivot = glm::vec3(centre.x, l.mouth.y - 0.2f * (eyeY - l.mouth.y), centre.z);
    return l;
}

Result<Avatar> loadAvatar(const std::string& spec, const AvatarOptions& options) {
    Avatar out;
    std::optional<NameMapping> mapping;
    if (!options.mappingFile.empty()) {
        VKFACE_ASSIGN(mapping, loadNameMapping(options.mappingFile));
    }
    if (spec == "reference") {
        VKFACE_ASSIGN(out.mesh, buildReferenceHead(options.appearance));
        VKFACE_ASSIGN(out.rig, retargetToRig(out.mesh, nullptr));
        return out;
    }
    GltfLoadReport report;
    VKFACE_ASSIGN(out.mesh, loadGltfAvatar(spec, &report));
    out.warnings = std::move(report.warnings);
    VKFACE_ASSIGN(out.rig, retargetToRig(out.mesh, mapping ? &*mapping : nullptr));
    out.mesh.landmarks = estimateLandmarks(out.mesh, out.rig);
    if (mapping) {
        out.mesh.landmarks.mouth = mapping->mouth.value_or(out.mesh.landmarks.mouth);
        out.mesh.landmarks.leftEye = mapping->leftEye.value_or(out.mesh.landmarks.leftEye);
        out.mesh.landmarks.rightEye = mapping->rightEye.value_or(out.mesh.landmarks.rightEye);
    }
    return out;
}

} // namespace vkface::renderer
