// The avatar rig of the paper (Section 4, "Facial Target Rig"): 57 blendshapes, 29 for speech (5 of them the
// tongue), 21 for FACS mouth expressions and 7 for the eye region. Defined here once, as data, and used as
// the networks' output names, by the renderer's retargeting and by the streamers.
//
// Each shape has the names it goes by elsewhere: ARKit's 52 (Apple's blendshape locations, also the names
// of most glTF avatars, e.g. ICT-FaceKit) and VRCFaceTracking's Unified Expressions. A shape that drives a
// left/right pair there (our browOuterUp → browOuterUpLeft and browOuterUpRight) lists each of them. A shape with no
// counterpart lists none and is simply not sent under that scheme.
//
// Left and right are the subject's own, as in ARKit.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

namespace vkface::rig {

enum class Group : std::uint8_t {
    Speech,    // mouth shapes of speech (visemes and articulators)
    Tongue,    // the 5 tongue shapes, part of the 29 speech shapes
    FacsMouth, // FACS-based lower-face expressions
    Eye,       // eye region: lids and brows
};

struct Blendshape {
    std::string_view name;
    Group group;
    std::array<std::string_view, 2> arkit;   // empty strings where there is no counterpart
    std::array<std::string_view, 4> unified; // VRCFaceTracking Unified Expressions
    std::string_view description;
};

constexpr std::size_t kShapeCount = 57;
constexpr std::size_t kSpeechCount = 29; // including the tongue
constexpr std::size_t kTongueCount = 5;
constexpr std::size_t kFacsMouthCount = 21;
constexpr std::size_t kEyeCount = 7;
// The mouth networks output the lower face (speech + FACS mouth, in rig order); the eye network the rest.
constexpr std::size_t kLowerFaceCount = kSpeechCount + kFacsMouthCount;

// All 57, in rig order: speech (tongue last within it), FACS mouth, eye region.
std::span<const Blendshape> shapes();
std::span<const Blendshape> lowerFace(); // the first 50
std::span<const Blendshape> eyeRegion(); // the last 7

std::optional<std::size_t> indexOf(std::string_view name);
const char* groupName(Group g);

} // namespace vkface::rig
