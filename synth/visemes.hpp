// Speech on the rig: espeak-ng's English phonemes turned into curves of the 29 speech shapes (mouth, jaw,
// visemes, tongue), with coarticulation after Cohen and Massaro: every phoneme is a gesture towards a target,
// with a dominance per articulator (lips and jaw; tongue) that rises from the phoneme's onset and decays after
// its end, and each shape at each instant is the dominance-weighted mean of the targets of the gestures then
// active. A bilabial thus closes the lips whatever the vowels around it do, while an alveolar leaves them to
// its neighbours and moves only the tongue. The shapes follow that blend at a bounded speed (a full swing
// takes at least 40 ms), so nothing changes by a step.
//
// A gesture starts at its phoneme's onset, never before: the audio's phoneme times are the visemes' onsets
// (within the rise of the first sample), which is how audio and labels agree by construction. Diphthongs and
// affricates are two gestures, the second from the middle of the phoneme.
#pragma once

#include "rig/rig.hpp"

#include <array>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace vkface::synth {

using SpeechWeights = std::array<float, rig::kSpeechCount>; // the first kSpeechCount rig shapes, rig order

struct VisemeTarget {
    SpeechWeights weights{};   // where the articulators go
    float lipDominance = 1;    // how strongly this sound holds the lips and jaw (shapes of group Speech)
    float tongueDominance = 1; // how strongly it holds the tongue (group Tongue)
};

// How espeak-ng's phoneme `name` moves the face: one target, or two for a glide (diphthongs "aI", "oU";
// affricates "tS", "dZ"). Pauses ("_", "_:", ...) are the rest target. `known` is false where the name is
// not in the table and a neutral vowel or consonant stands in (by its first character).
struct PhonemeGesture {
    std::vector<VisemeTarget> parts;
    bool pause = false;
    bool known = true;
};
PhonemeGesture phonemeGesture(std::string_view name);

// The rig shape a phoneme's first part moves most (the one a viewer would call its viseme), or -1 for a
// pause or a sound with no visible target (h, the glottal stop).
int primaryShape(std::string_view name);

// One phoneme on the performance's clock: it sounds from `onset` to `end` (the next phoneme's onset, or the
// end of its utterance).
struct TimedPhoneme {
    std::string name;
    double onset = 0;
    double end = 0;
};

struct SpeechOptions {
    double rate = 240;      // samples per second of the curves
    float articulation = 1; // scales the opening gestures (jaw, visemes, rounding); contacts (lips closed,
                            // tongue on the ridge) are reached whatever the subject's articulation
};

// The speech shapes' curves at samples k / rate for k in [0, samples), each weight in [0, 1].
std::vector<SpeechWeights> speechCurves(std::span<const TimedPhoneme> phonemes, std::size_t samples,
                                        const SpeechOptions& options);

} // namespace vkface::synth
