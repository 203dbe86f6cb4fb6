// The rig's 57 shapes as muscle controls of the reference head (head_model.hpp). Visemes are mixtures of the
// articulators; the tongue shapes open the mouth a little where the tongue would otherwise be hidden.
#include "renderer/head_shapes.hpp"

#include "rig/rig.hpp"

#include <string_view>

namespace vkface::renderer::head {

namespace {

constexpr int L = 0, R = 1;

using Setter = void (*)(Controls&);

struct ShapeControls {
    std::string_view name;
    Setter set;
};

// clang-format off
constexpr ShapeControls kShapes[] = {
    {"jawOpen",             [](Controls& c) { c.jawOpen = 1; }},
    {"jawForward",          [](Controls& c) { c.jawForward = 1; }},
    {"mouthClose",          [](Controls& c) { c.lipsClose = 1; }},
    {"mouthFunnel",         [](Controls& c) { c.funnel = 1; c.jawOpen = 0.12f; }},
    {"mouthPucker",         [](Controls& c) { c.pucker = 1; }},
    {"mouthRollLower",      [](Controls& c) { c.rollLower = 1; }},
    {"mouthRollUpper",      [](Controls& c) { c.rollUpper = 1; }},
    {"mouthShrugLower",     [](Controls& c) { c.shrugLower = 1; }},
    {"mouthShrugUpper",     [](Controls& c) { c.shrugUpper = 1; }},
    {"mouthPressLeft",      [](Controls& c) { c.lipPress[L] = 1; }},
    {"mouthPressRight",     [](Controls& c) { c.lipPress[R] = 1; }},
    {"mouthLowerDownLeft",  [](Controls& c) { c.lowerLipDown[L] = 1; }},
    {"mouthLowerDownRight", [](Controls& c) { c.lowerLipDown[R] = 1; }},
    {"mouthUpperUpLeft",    [](Controls& c) { c.upperLipUp[L] = 1; }},
    {"mouthUpperUpRight",   [](Controls& c) { c.upperLipUp[R] = 1; }},
    {"mouthStretchLeft",    [](Controls& c) { c.cornerOut[L] = 1; }},
    {"mouthStretchRight",   [](Controls& c) { c.cornerOut[R] = 1; }},
    {"visemeFF",            [](Controls& c) { c.lowerLipBite = 0.8f; c.jawOpen = 0.06f; c.upperLipUp = {0.2f, 0.2f}; }},
    {"visemeSS",            [](Controls& c) { c.jawOpen = 0.06f; c.cornerOut = {0.45f, 0.45f}; c.upperLipUp = {0.3f, 0.3f};
                                              c.lowerLipDown = {0.35f, 0.35f}; }},
    {"visemeCH",            [](Controls& c) { c.funnel = 0.7f; c.pucker = 0.2f; c.jawOpen = 0.1f; c.upperLipUp = {0.2f, 0.2f}; }},
    {"visemeAA",            [](Controls& c) { c.jawOpen = 0.75f; c.tongueDown = 0.35f; c.lowerLipDown = {0.2f, 0.2f}; }},
    {"visemeEE",            [](Controls& c) { c.jawOpen = 0.15f; c.cornerOut = {0.6f, 0.6f}; c.cornerUp = {0.2f, 0.2f};
                                              c.upperLipUp = {0.2f, 0.2f}; c.lowerLipDown = {0.25f, 0.25f}; }},
    {"visemeIH",            [](Controls& c) { c.jawOpen = 0.35f; c.cornerOut = {0.3f, 0.3f}; c.upperLipUp = {0.1f, 0.1f}; }},
    {"visemeOH",            [](Controls& c) { c.jawOpen = 0.45f; c.pucker = 0.45f; c.funnel = 0.35f; }},
    {"tongueOut",           [](Controls& c) { c.tongueOut = 1; c.jawOpen = 0.22f; c.lowerLipDown = {0.35f, 0.35f}; }},
    {"tongueUp",            [](Controls& c) { c.tongueUp = 1; c.jawOpen = 0.35f; }},
    {"tongueDown",          [](Controls& c) { c.tongueDown = 1; c.jawOpen = 0.3f; }},
    {"tongueCurlUp",        [](Controls& c) { c.tongueCurl = 1; c.jawOpen = 0.35f; }},
    {"tongueBack",          [](Controls& c) { c.tongueBack = 1; c.jawOpen = 0.3f; }},
    {"mouthSmileLeft",      [](Controls& c) { c.cornerUp[L] = 1; c.cheekRaise[L] = 0.3f; }},
    {"mouthSmileRight",     [](Controls& c) { c.cornerUp[R] = 1; c.cheekRaise[R] = 0.3f; }},
    {"mouthFrownLeft",      [](Controls& c) { c.cornerDown[L] = 1; }},
    {"mouthFrownRight",     [](Controls& c) { c.cornerDown[R] = 1; }},
    {"mouthDimpleLeft",     [](Controls& c) { c.cornerBack[L] = 1; }},
    {"mouthDimpleRight",    [](Controls& c) { c.cornerBack[R] = 1; }},
    {"mouthLeft",           [](Controls& c) { c.mouthShift = 1; }},
    {"mouthRight",          [](Controls& c) { c.mouthShift = -1; }},
    {"jawLeft",             [](Controls& c) { c.jawSide = 1; }},
    {"jawRight",            [](Controls& c) { c.jawSide = -1; }},
    {"cheekPuff",           [](Controls& c) { c.cheekPuff = 1; c.lipPress = {0.3f, 0.3f}; }},
    {"cheekSuck",           [](Controls& c) { c.cheekSuck = 1; c.pucker = 0.15f; }},
    {"cheekSquintLeft",     [](Controls& c) { c.cheekRaise[L] = 1; c.lowerLidRaise[L] = 0.3f; c.cornerUp[L] = 0.15f; }},
    {"cheekSquintRight",    [](Controls& c) { c.cheekRaise[R] = 1; c.lowerLidRaise[R] = 0.3f; c.cornerUp[R] = 0.15f; }},
    // The sneer's muscle lifts the upper lip with the nostril.
    {"noseSneerLeft",       [](Controls& c) { c.noseSneer[L] = 1; c.browDown[L] = 0.2f; c.upperLipUp[L] = 0.35f; }},
    {"noseSneerRight",      [](Controls& c) { c.noseSneer[R] = 1; c.browDown[R] = 0.2f; c.upperLipUp[R] = 0.35f; }},
    {"mouthTightenLeft",    [](Controls& c) { c.lipTighten[L] = 1; }},
    {"mouthTightenRight",   [](Controls& c) { c.lipTighten[R] = 1; }},
    {"mouthLowerLipBite",   [](Controls& c) { c.lowerLipBite = 1; c.jawOpen = 0.05f; }},
    {"mouthUpperLipBite",   [](Controls& c) { c.upperLipBite = 1; c.jawForward = 0.5f; c.jawOpen = 0.05f; }},
    {"jawClench",           [](Controls& c) { c.jawClench = 1; c.lipPress = {0.5f, 0.5f}; }},
    {"eyeBlinkLeft",        [](Controls& c) { c.upperLidClose[L] = 1; c.lowerLidRaise[L] = 1; }},
    {"eyeBlinkRight",       [](Controls& c) { c.upperLidClose[R] = 1; c.lowerLidRaise[R] = 1; }},
    {"eyeSquintLeft",       [](Controls& c) { c.upperLidClose[L] = 0.2f; c.lowerLidRaise[L] = 0.55f; c.cheekRaise[L] = 0.3f; }},
    {"eyeSquintRight",      [](Controls& c) { c.upperLidClose[R] = 0.2f; c.lowerLidRaise[R] = 0.55f; c.cheekRaise[R] = 0.3f; }},
    {"browInnerUp",         [](Controls& c) { c.browInnerUp = {1, 1}; }},
    {"browOuterUp",         [](Controls& c) { c.browOuterUp = {1, 1}; }},
    {"browDown",            [](Controls& c) { c.browDown = {1, 1}; c.upperLidClose = {0.1f, 0.1f}; }},
};
// clang-format on

static_assert(std::size(kShapes) == rig::kShapeCount);

} // namespace

Controls shapeControls(std::size_t rigIndex) {
    VKFACE_CHECK(rigIndex < rig::kShapeCount);
    VKFACE_CHECK(kShapes[rigIndex].name == rig::shapes()[rigIndex].name);
    Controls c;
    kShapes[rigIndex].set(c);
    return c;
}

} // namespace vkface::renderer::head
