// Retargeting: how the weights of the rig's 57 shapes (rig/rig.hpp, the networks' output) drive an avatar's
// own targets. It is a sparse matrix M (one row per avatar target) with a bias: target weights = bias + M · w,
// applied on the device by retarget.comp, so the weights never visit the host.
//
// By name, a target matches a rig shape when its name is the shape's own, one of its ARKit names or one of
// its Unified Expressions names, compared without case or separators and with `_L`/`_R` read as Left/Right
// (ICT's `mouthSmile_L` is ARKit's `mouthSmileLeft`). A target that is one side of a name the rig has whole
// (ICT's `browInnerUp_L` and `browInnerUp_R`, `cheekPuff_L` and `cheekPuff_R`) is driven by that shape, so
// one weight drives both sides. Other naming schemes use a mapping file (JSON):
//
//   { "targets": { "JawDrop": "jawOpen",                         // a rig, ARKit or Unified name
//                  "Smile":   { "mouthSmileLeft": 0.5, "mouthSmileRight": 0.5 } },   // a weighted sum
//     "ignore":  [ "Breathe" ],                                   // never driven
//     "landmarks": { "mouth": [0, -0.07, 0.1], "leftEye": [...], "rightEye": [...] } }  // optional
//
// Entries of the file take precedence over name matching; the remaining targets are matched by name.
#pragma once

#include "core/result.hpp"
#include "renderer/avatar_mesh.hpp"

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace vkface::renderer {

struct RetargetMatrix {
    std::uint32_t inputCount = 0;           // weights read per frame
    std::vector<std::uint32_t> rowStart{0}; // targetCount + 1
    std::vector<std::uint32_t> column;      // input index of each non-zero
    std::vector<float> value;               // its coefficient
    std::vector<float> bias;                // per target

    std::uint32_t targetCount() const { return static_cast<std::uint32_t>(bias.size()); }
    // bias + M · input, on the host (the reference for retarget.comp).
    std::vector<float> apply(std::span<const float> input) const;
};

// Each target driven by the input of the same index: for rendering an avatar's own target weights.
RetargetMatrix identityRetarget(std::uint32_t targetCount);

struct NameMapping {
    std::map<std::string, std::vector<std::pair<std::size_t, float>>> targets; // target → (rig shape, coefficient)
    std::vector<std::string> ignore;
    std::optional<glm::vec3> mouth, leftEye, rightEye;
};

Result<NameMapping> parseNameMapping(std::string_view json, std::string_view what);
Result<NameMapping> loadNameMapping(const std::filesystem::path& path);

struct RetargetReport {
    std::vector<std::string> missingRigShapes; // rig shapes that drive none of the avatar's targets
    std::vector<std::string> undrivenTargets;  // avatar targets no rig shape drives (they keep their default)
    std::size_t drivenTargets = 0;
    // "the avatar has no targets for 5 of the rig's 57 shapes (they will not move it): tongueOut, ..."; empty
    // when every shape drives something.
    std::string missingWarning() const;
};

struct Retargeting {
    RetargetMatrix matrix;
    RetargetReport report;
};

// The rig → avatar matrix for `mesh`'s targets, by name and by `mapping` when given. An entry of the mapping
// that names no target of the avatar, or a rig shape that does not exist, is an Error.
Result<Retargeting> retargetToRig(const AvatarMesh& mesh, const NameMapping* mapping);

// The rig shape a name stands for (rig, ARKit or Unified Expressions name, in any case, `_L`/`_R` read as
// Left/Right), and whether it is one side of a shape the rig has whole.
struct NameMatch {
    std::size_t shape = 0;
    bool splitSide = false;
};
std::optional<NameMatch> matchRigName(std::string_view name);

} // namespace vkface::renderer
