// The expressions a script may ask for (the paper's Section 4): FACS-based mouth expressions, which between
// them move every FACS mouth shape of the rig and the speech shapes that speech alone rarely pushes far (lips
// rolled in, chin raised, lips stretched), and eye-region expressions (squints, brows up and down, eyes
// closed, winks), and speech poses: visemes and tongue positions held without sound, which speech shows only
// in passing. Each is a set of rig targets, held with an attack, a hold and a release.
#pragma once

#include "synth/performance.hpp"

#include <string_view>
#include <utility>
#include <vector>

namespace vkface::synth {

// Mouth expressions are scaled by the subject's expressiveness; speech poses (visemes held silently) by its
// articulation, as speech is; both are lower-face items of a script (SegmentKind::Expression).
enum class ExpressionRegion { Mouth, SpeechPose, Eye };

struct Expression {
    std::string_view name;
    ExpressionRegion region = ExpressionRegion::Mouth;
    std::vector<std::pair<std::size_t, float>> targets; // rig index, weight at full strength
    bool withSpeech = false;                            // natural to hold while talking (a script's overlay)
};

// Every expression, mouth ones first, in a fixed order.
const std::vector<Expression>& expressions();
// Null when there is no expression of that name.
const Expression* findExpression(std::string_view name);

// How strongly an expression held from `start` shows at time t: rises over `attack`, holds (with a slow
// wobble of a few percent, as nobody holds a face perfectly still), falls over `release`; 0 outside.
// Continuous with its slope everywhere.
struct Envelope {
    double start = 0;
    double attack = 0.4;
    double hold = 1.0;
    double release = 0.5;
    double wobblePeriod = 1.7; // seconds
    double wobble = 0.04;      // relative depth

    double end() const { return start + attack + hold + release; }
    double at(double t) const;
};

} // namespace vkface::synth
