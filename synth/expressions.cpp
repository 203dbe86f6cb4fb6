#include "synth/expressions.hpp"

#include "core/result.hpp"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <numbers>
#include <optional>

namespace vkface::synth {

namespace {

struct Spec {
    std::string_view name;
    ExpressionRegion region;
    std::initializer_list<std::pair<std::string_view, float>> targets;
    bool withSpeech;
};

constexpr ExpressionRegion M = ExpressionRegion::Mouth;
constexpr ExpressionRegion E = ExpressionRegion::Eye;
constexpr ExpressionRegion P = ExpressionRegion::SpeechPose;

// Primary shapes at full strength (1), so that a subject of low expressiveness still pushes them past half;
// secondary ones as the muscles drag them along.
// clang-format off
const std::initializer_list<Spec> kSpecs = {
    {"smile",           M, {{"mouthSmileLeft", 1}, {"mouthSmileRight", 1}, {"cheekSquintLeft", 0.4f}, {"cheekSquintRight", 0.4f}}, true},
    {"grin",            M, {{"mouthSmileLeft", 1}, {"mouthSmileRight", 1}, {"cheekSquintLeft", 1}, {"cheekSquintRight", 1}, {"mouthStretchLeft", 0.3f}, {"mouthStretchRight", 0.3f}, {"jawOpen", 0.2f}, {"eyeSquintLeft", 0.3f}, {"eyeSquintRight", 0.3f}}, false},
    {"smileLeft",       M, {{"mouthSmileLeft", 1}, {"cheekSquintLeft", 0.5f}}, true},
    {"smileRight",      M, {{"mouthSmileRight", 1}, {"cheekSquintRight", 0.5f}}, true},
    {"frown",           M, {{"mouthFrownLeft", 1}, {"mouthFrownRight", 1}, {"mouthShrugLower", 0.3f}}, true},
    {"surprise",        M, {{"jawOpen", 0.9f}, {"mouthFunnel", 0.2f}, {"browInnerUp", 1}, {"browOuterUp", 1}}, false},
    {"jawDrop",         M, {{"jawOpen", 1}}, false},
    {"pucker",          M, {{"mouthPucker", 1}}, false},
    {"funnel",          M, {{"mouthFunnel", 1}, {"jawOpen", 0.15f}}, false},
    {"cheekPuff",       M, {{"cheekPuff", 1}, {"mouthClose", 0.3f}}, false},
    {"cheekSuck",       M, {{"cheekSuck", 1}, {"mouthPucker", 0.2f}}, false},
    {"cheekSquint",     M, {{"cheekSquintLeft", 1}, {"cheekSquintRight", 1}, {"eyeSquintLeft", 0.3f}, {"eyeSquintRight", 0.3f}}, true},
    {"jawLeft",         M, {{"jawLeft", 1}}, false},
    {"jawRight",        M, {{"jawRight", 1}}, false},
    {"jawForward",      M, {{"jawForward", 1}}, false},
    {"mouthLeft",       M, {{"mouthLeft", 1}}, false},
    {"mouthRight",      M, {{"mouthRight", 1}}, false},
    {"tongueOut",       M, {{"tongueOut", 1}, {"jawOpen", 0.3f}}, false},
    {"lowerLipBite",    M, {{"mouthLowerLipBite", 1}}, false},
    {"upperLipBite",    M, {{"mouthUpperLipBite", 1}}, false},
    {"dimple",          M, {{"mouthDimpleLeft", 1}, {"mouthDimpleRight", 1}}, true},
    {"sneer",           M, {{"noseSneerLeft", 1}, {"noseSneerRight", 1}, {"mouthUpperUpLeft", 0.4f}, {"mouthUpperUpRight", 0.4f}}, true},
    {"upperLipRaise",   M, {{"mouthUpperUpLeft", 1}, {"mouthUpperUpRight", 1}}, false},
    {"lowerLipDepress", M, {{"mouthLowerDownLeft", 1}, {"mouthLowerDownRight", 1}, {"jawOpen", 0.1f}}, false},
    {"lipStretch",      M, {{"mouthStretchLeft", 1}, {"mouthStretchRight", 1}}, false},
    {"lipSuck",         M, {{"mouthRollLower", 1}, {"mouthRollUpper", 1}}, false},
    {"chinRaise",       M, {{"mouthShrugLower", 1}, {"mouthShrugUpper", 1}, {"mouthClose", 0.3f}}, false},
    {"press",           M, {{"mouthPressLeft", 1}, {"mouthPressRight", 1}, {"mouthClose", 0.4f}}, false},
    {"tighten",         M, {{"mouthTightenLeft", 1}, {"mouthTightenRight", 1}}, true},
    {"clench",          M, {{"jawClench", 1}, {"mouthPressLeft", 0.3f}, {"mouthPressRight", 0.3f}}, false},
    // Speech poses: sounds held silently, as actors hold them for a rig; speech alone shows most visemes
    // only for tens of milliseconds at a time.
    {"poseAA",          P, {{"visemeAA", 1}, {"tongueDown", 0.8f}}, false},
    {"poseEE",          P, {{"visemeEE", 1}}, false},
    {"poseIH",          P, {{"visemeIH", 1}}, false},
    {"poseOH",          P, {{"visemeOH", 1}}, false},
    {"poseFF",          P, {{"visemeFF", 1}}, false},
    {"poseSS",          P, {{"visemeSS", 1}}, false},
    {"poseSH",          P, {{"visemeCH", 1}}, false},
    {"poseMM",          P, {{"mouthClose", 1}, {"mouthPressLeft", 0.3f}, {"mouthPressRight", 0.3f}}, false},
    {"poseLL",          P, {{"tongueUp", 1}, {"visemeIH", 0.3f}}, false},
    {"poseRR",          P, {{"tongueCurlUp", 1}, {"mouthPucker", 0.3f}}, false},
    {"poseNG",          P, {{"tongueBack", 1}, {"visemeIH", 0.2f}}, false},
    {"squint",          E, {{"eyeSquintLeft", 1}, {"eyeSquintRight", 1}}, true},
    {"browsUp",         E, {{"browInnerUp", 1}, {"browOuterUp", 1}}, true},
    {"browInnerUp",     E, {{"browInnerUp", 1}}, true},
    {"browOuterUp",     E, {{"browOuterUp", 1}}, false},
    {"browDown",        E, {{"browDown", 1}, {"eyeSquintLeft", 0.3f}, {"eyeSquintRight", 0.3f}}, true},
    {"eyesClosed",      E, {{"eyeBlinkLeft", 1}, {"eyeBlinkRight", 1}}, false},
    {"winkLeft",        E, {{"eyeBlinkLeft", 1}, {"cheekSquintLeft", 0.3f}}, false},
    {"winkRight",       E, {{"eyeBlinkRight", 1}, {"cheekSquintRight", 0.3f}}, false},
};
// clang-format on

} // namespace

const std::vector<Expression>& expressions() {
    static const std::vector<Expression> all = [] {
        std::vector<Expression> v;
        for (const Spec& spec : kSpecs) {
            Expression e{spec.name, spec.region, {}, spec.withSpeech};
            for (const auto& [shape, weight] : spec.targets) {
                const std::optional<std::size_t> index = rig::indexOf(shape);
                VKFACE_CHECK(index.has_value());
                e.targets.emplace_back(*index, weight);
            }
            v.push_back(std::move(e));
        }
        return v;
    }();
    return all;
}

const Expression* findExpression(std::string_view name) {
    for (const Expression& e : expressions()) {
        if (e.name == name) {
            return &e;
        }
    }
    return nullptr;
}

std::vector<std::string> expressionNames() {
    std::vector<std::string> names;
    for (const Expression& e : expressions()) {
        names.emplace_back(e.name);
    }
    return names;
}

double Envelope::at(double t) const {
    const double x = t - start;
    if (x <= 0 || x >= attack + hold + release) {
        return 0;
    }
    const auto ease = [](double u) { return 0.5 - 0.5 * std::cos(std::numbers::pi * std::clamp(u, 0.0, 1.0)); };
    double level = 1;
    if (x < attack) {
        level = ease(x / attack);
    } else if (x > attack + hold) {
        level = 1 - ease((x - attack - hold) / release);
    }
    // The wobble starts and ends at zero depth, so the envelope stays 0 at both ends.
    const double depth = wobble * 0.5 * (1 - std::cos(2 * std::numbers::pi * x / wobblePeriod));
    return level * (1 - depth);
}

} // namespace vkface::synth
