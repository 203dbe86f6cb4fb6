#include "rig/rig.hpp"

namespace vkface::rig {

namespace {

using G = Group;

// clang-format off
constexpr Blendshape kShapes[kShapeCount] = {
    // Speech: 24 mouth shapes ...
    {"jawOpen",             G::Speech, {"jawOpen", ""},             {"JawOpen", ""},                         "jaw rotates open"},
    {"jawForward",          G::Speech, {"jawForward", ""},          {"JawForward", ""},                      "jaw slides forward"},
    {"mouthClose",          G::Speech, {"mouthClose", ""},          {"MouthClosed", ""},                     "lips meet while the jaw is open"},
    {"mouthFunnel",         G::Speech, {"mouthFunnel", ""},         {"LipFunnelUpperLeft", "LipFunnelUpperRight", "LipFunnelLowerLeft", "LipFunnelLowerRight"}, "lips flare into a funnel (sh, ch)"},
    {"mouthPucker",         G::Speech, {"mouthPucker", ""},         {"LipPuckerUpperLeft", "LipPuckerUpperRight", "LipPuckerLowerLeft", "LipPuckerLowerRight"}, "lips push forward and narrow (oo, w)"},
    {"mouthRollLower",      G::Speech, {"mouthRollLower", ""},      {"LipSuckLowerLeft", "LipSuckLowerRight"}, "lower lip rolls in over the teeth"},
    {"mouthRollUpper",      G::Speech, {"mouthRollUpper", ""},      {"LipSuckUpperLeft", "LipSuckUpperRight"}, "upper lip rolls in over the teeth"},
    {"mouthShrugLower",     G::Speech, {"mouthShrugLower", ""},     {"MouthRaiserLower", ""},                "lower lip and chin push up"},
    {"mouthShrugUpper",     G::Speech, {"mouthShrugUpper", ""},     {"MouthRaiserUpper", ""},                "upper lip pushes up"},
    {"mouthPressLeft",      G::Speech, {"mouthPressLeft", ""},      {"MouthPressLeft", ""},                  "lips press together, left"},
    {"mouthPressRight",     G::Speech, {"mouthPressRight", ""},     {"MouthPressRight", ""},                 "lips press together, right"},
    {"mouthLowerDownLeft",  G::Speech, {"mouthLowerDownLeft", ""},  {"MouthLowerDownLeft", ""},              "lower lip pulls down, left"},
    {"mouthLowerDownRight", G::Speech, {"mouthLowerDownRight", ""}, {"MouthLowerDownRight", ""},             "lower lip pulls down, right"},
    {"mouthUpperUpLeft",    G::Speech, {"mouthUpperUpLeft", ""},    {"MouthUpperUpLeft", ""},                "upper lip lifts, left"},
    {"mouthUpperUpRight",   G::Speech, {"mouthUpperUpRight", ""},   {"MouthUpperUpRight", ""},               "upper lip lifts, right"},
    {"mouthStretchLeft",    G::Speech, {"mouthStretchLeft", ""},    {"MouthStretchLeft", ""},                "mouth corner stretches sideways, left"},
    {"mouthStretchRight",   G::Speech, {"mouthStretchRight", ""},   {"MouthStretchRight", ""},               "mouth corner stretches sideways, right"},
    {"visemeFF",            G::Speech, {"", ""},                    {"", ""},                                "lower lip under the upper teeth (f, v)"},
    {"visemeSS",            G::Speech, {"", ""},                    {"", ""},                                "teeth nearly closed, lips spread (s, z)"},
    {"visemeCH",            G::Speech, {"", ""},                    {"", ""},                                "lips forward and open, teeth close (ch, j, sh)"},
    {"visemeAA",            G::Speech, {"", ""},                    {"", ""},                                "open low vowel (father)"},
    {"visemeEE",            G::Speech, {"", ""},                    {"", ""},                                "spread vowel (see)"},
    {"visemeIH",            G::Speech, {"", ""},                    {"", ""},                                "half-open vowel (bit, bet)"},
    {"visemeOH",            G::Speech, {"", ""},                    {"", ""},                                "rounded open vowel (go)"},
    // ... and the tongue.
    {"tongueOut",           G::Tongue, {"tongueOut", ""},           {"TongueOut", ""},                       "tongue extends past the teeth (th)"},
    {"tongueUp",            G::Tongue, {"", ""},                    {"TongueUp", ""},                        "tip raised to the ridge behind the teeth (l, t, d, n)"},
    {"tongueDown",          G::Tongue, {"", ""},                    {"TongueDown", ""},                      "tongue lowered and flat in the jaw (aa)"},
    {"tongueCurlUp",        G::Tongue, {"", ""},                    {"TongueCurlUp", ""},                    "tip curls up and back (r)"},
    {"tongueBack",          G::Tongue, {"", ""},                    {"TongueSquish", ""},                    "body bunches up at the back (k, g, ng)"},
    // FACS mouth expressions.
    {"mouthSmileLeft",      G::FacsMouth, {"mouthSmileLeft", ""},   {"MouthCornerPullLeft", ""},             "AU12 lip corner puller, left"},
    {"mouthSmileRight",     G::FacsMouth, {"mouthSmileRight", ""},  {"MouthCornerPullRight", ""},            "AU12 lip corner puller, right"},
    {"mouthFrownLeft",      G::FacsMouth, {"mouthFrownLeft", ""},   {"MouthFrownLeft", ""},                  "AU15 lip corner depressor, left"},
    {"mouthFrownRight",     G::FacsMouth, {"mouthFrownRight", ""},  {"MouthFrownRight", ""},                 "AU15 lip corner depressor, right"},
    {"mouthDimpleLeft",     G::FacsMouth, {"mouthDimpleLeft", ""},  {"MouthDimpleLeft", ""},                 "AU14 dimpler, left"},
    {"mouthDimpleRight",    G::FacsMouth, {"mouthDimpleRight", ""}, {"MouthDimpleRight", ""},                "AU14 dimpler, right"},
    {"mouthLeft",           G::FacsMouth, {"mouthLeft", ""},        {"MouthUpperLeft", "MouthLowerLeft"},    "both lips shift to the left"},
    {"mouthRight",          G::FacsMouth, {"mouthRight", ""},       {"MouthUpperRight", "MouthLowerRight"},  "both lips shift to the right"},
    {"jawLeft",             G::FacsMouth, {"jawLeft", ""},          {"JawLeft", ""},                         "AU30 jaw sideways, left"},
    {"jawRight",            G::FacsMouth, {"jawRight", ""},         {"JawRight", ""},                        "AU30 jaw sideways, right"},
    {"cheekPuff",           G::FacsMouth, {"cheekPuff", ""},        {"CheekPuffLeft", "CheekPuffRight"},     "AU34 cheeks puff out"},
    {"cheekSuck",           G::FacsMouth, {"", ""},                 {"CheekSuckLeft", "CheekSuckRight"},     "AU35 cheeks suck in"},
    {"cheekSquintLeft",     G::FacsMouth, {"cheekSquintLeft", ""},  {"CheekSquintLeft", ""},                 "AU6 cheek raiser, left"},
    {"cheekSquintRight",    G::FacsMouth, {"cheekSquintRight", ""}, {"CheekSquintRight", ""},                "AU6 cheek raiser, right"},
    {"noseSneerLeft",       G::FacsMouth, {"noseSneerLeft", ""},    {"NoseSneerLeft", ""},                   "AU9 nose wrinkler, left"},
    {"noseSneerRight",      G::FacsMouth, {"noseSneerRight", ""},   {"NoseSneerRight", ""},                  "AU9 nose wrinkler, right"},
    {"mouthTightenLeft",    G::FacsMouth, {"", ""},                 {"MouthTightenerLeft", ""},              "AU23 lip tightener, left"},
    {"mouthTightenRight",   G::FacsMouth, {"", ""},                 {"MouthTightenerRight", ""},             "AU23 lip tightener, right"},
    {"mouthLowerLipBite",   G::FacsMouth, {"", ""},                 {"", ""},                                "AU32 lower lip bitten by the upper teeth"},
    {"mouthUpperLipBite",   G::FacsMouth, {"", ""},                 {"", ""},                                "upper lip bitten by the lower teeth"},
    {"jawClench",           G::FacsMouth, {"", ""},                 {"JawClench", ""},                       "AU31 jaw clencher"},
    // Eye region.
    {"eyeBlinkLeft",        G::Eye, {"eyeBlinkLeft", ""},           {"EyeClosedLeft", ""},                   "upper lid closes, left"},
    {"eyeBlinkRight",       G::Eye, {"eyeBlinkRight", ""},          {"EyeClosedRight", ""},                  "upper lid closes, right"},
    {"eyeSquintLeft",       G::Eye, {"eyeSquintLeft", ""},          {"EyeSquintLeft", ""},                   "AU7 lid tightener, left"},
    {"eyeSquintRight",      G::Eye, {"eyeSquintRight", ""},         {"EyeSquintRight", ""},                  "AU7 lid tightener, right"},
    {"browInnerUp",         G::Eye, {"browInnerUp", ""},            {"BrowInnerUpLeft", "BrowInnerUpRight"}, "AU1 inner brow raiser"},
    {"browOuterUp",         G::Eye, {"browOuterUpLeft", "browOuterUpRight"}, {"BrowOuterUpLeft", "BrowOuterUpRight"}, "AU2 outer brow raiser"},
    {"browDown",            G::Eye, {"browDownLeft", "browDownRight"}, {"BrowLowererLeft", "BrowLowererRight"}, "AU4 brow lowerer"},
};
// clang-format on

constexpr std::size_t countGroup(Group g) {
    std::size_t n = 0;
    for (const Blendshape& s : kShapes) {
        n += s.group == g ? 1 : 0;
    }
    return n;
}
static_assert(countGroup(G::Speech) + countGroup(G::Tongue) == kSpeechCount);
static_assert(countGroup(G::Tongue) == kTongueCount);
static_assert(countGroup(G::FacsMouth) == kFacsMouthCount);
static_assert(countGroup(G::Eye) == kEyeCount);

} // namespace

std::span<const Blendshape> shapes() {
    return kShapes;
}
std::span<const Blendshape> lowerFace() {
    return std::span(kShapes).first(kLowerFaceCount);
}
std::span<const Blendshape> eyeRegion() {
    return std::span(kShapes).subspan(kLowerFaceCount);
}

std::optional<std::size_t> indexOf(std::string_view name) {
    for (std::size_t i = 0; i < kShapeCount; ++i) {
        if (kShapes[i].name == name) {
            return i;
        }
    }
    return std::nullopt;
}

const char* groupName(Group g) {
    switch (g) {
    case G::Speech:
        return "speech";
    case G::Tongue:
        return "tongue";
    case G::FacsMouth:
        return "facs-mouth";
    case G::Eye:
        return "eye";
    }
    return "?";
}

} // namespace vkface::rig
