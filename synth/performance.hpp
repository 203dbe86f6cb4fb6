// The synthetic HMD user's performance: the rig's 57 weights, the neutral label, the head's rotation and the
// audio over time, generated together from one script and one identity (the paper's Section 4 protocol:
// Harvard sentences, FACS mouth expressions, eye-region expressions, neutral stretches between them).
//
// Speech comes from espeak-ng (align/speech_corpus.hpp): the same call gives the audio and the phoneme
// onsets, and the onsets drive the visemes, so audio and labels agree by construction. Weights are curves
// sampled densely (kCurveRate) and read at any time by linear interpolation, so the mouth camera (30 fps)
// and the eye camera (60 fps) each sample the same performance on their own clock.
//
// Everything is deterministic: the same identity and script give the same curves and audio, byte for byte,
// on every machine (no std:: distributions, whose output differs between standard libraries).
#pragma once

#include "align/speech_corpus.hpp"
#include "core/result.hpp"
#include "renderer/reference_head.hpp"
#include "renderer/scene.hpp"
#include "rig/rig.hpp"

#include <glm/gtc/quaternion.hpp>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace vkface::synth {

using Weights = std::array<float, rig::kShapeCount>;

// Training and held-out subjects come from disjoint seed ranges, so a held-out subject shares no appearance,
// voice, tempo or lighting with any training subject.
enum class Split { Training, HeldOut };
const char* splitName(Split split);
// The seed of the index-th identity of a split: training seeds are in [1, 2^31), held-out ones in [2^31, 2^32).
std::uint32_t identitySeed(Split split, std::uint32_t index);
Split splitOfSeed(std::uint32_t seed);

// The conditions of one recording session of a subject: how the headset sits and how the room is lit.
struct SessionConditions {
    renderer::Slippage slippage;      // where the headset sits at the session's start
    renderer::Slippage slippageDrift; // how far it has moved by the session's end (it drifts slowly, smoothly)
    renderer::Lighting lighting;      // room light from bright to dark (LEDs only), LED strength
    float noise = 0.01f;              // sensor noise, standard deviation in [0, 1] pixel units
    float exposure = 1.0f;            // gain on the linear image; 1 as metered
};

// A synthetic subject: everything that makes one person's performance differ from another's.
struct Identity {
    std::uint32_t seed = 0;
    renderer::Appearance appearance;
    align::Voice voice;          // espeak-ng voice, speed (words per minute) and pitch
    double tempo = 1.0;          // personal tempo of expressions, pauses and head sway (> 1 is faster)
    float expressiveness = 1.0f; // scales how far expressions and visemes go, within [0.6, 1.3]
    float blinksPerMinute = 17;  // natural rates are about 10-25
    float slippageScale = 1.0f;  // how loosely this subject wears the headset

    // A plausible random subject; the same seed gives the same subject everywhere.
    static Identity random(std::uint32_t seed);
    // The conditions of this subject's session `session` (0, 1, ...), deterministic in (seed, session).
    SessionConditions conditions(std::uint32_t session) const;
};

// What a stretch of the performance is, for summaries and for training on a part of it (Table 1).
enum class SegmentKind { Neutral, Sentence, Expression, EyeExpression };
const char* segmentKindName(SegmentKind kind);

struct Segment {
    SegmentKind kind = SegmentKind::Neutral;
    std::string label; // the sentence's text, or the expression's name ("smile", "cheekPuff", ...)
    double start = 0;  // seconds
    double end = 0;
    std::string overlay; // the expression held along with it (ScriptItem::overlay), or empty
};

// What the subject is asked to do, in order. Items are separated by neutral stretches.
struct ScriptItem {
    SegmentKind kind = SegmentKind::Neutral;
    std::string text;    // the sentence to speak, or the expression's name (see expressionNames())
    double seconds = 0;  // how long to hold an expression or a neutral stretch (0: a natural length)
    std::string overlay; // an expression held along with the item, or empty: while speaking a sentence
                         // ("smile" while talking), or an eye-region one with a mouth expression ("browsUp"
                         // while puffing the cheeks: the two cameras see separate regions)
};

struct Script {
    std::vector<ScriptItem> items;

    // The paper's protocol for one subject: `sentences` (Harvard sentences) spoken, each FACS mouth
    // expression and speech pose held `repetitions` times, each eye-region expression `repetitions` times
    // (overlaid on mouth expressions, so the protocol is no longer than it must be), blinks throughout, some
    // sentences spoken with an expression overlaid, neutral stretches around everything; order shuffled by
    // `seed`.
    static Script protocol(const std::vector<std::string>& sentences, std::uint32_t seed, int repetitions = 2);
};

// The expressions a script may name: the FACS mouth set, speech poses (visemes held silently) and the
// eye-region set (synth/expressions.hpp).
std::vector<std::string> expressionNames();

// Checks what espeak-ng would not say: a rate outside [80, 450] words per minute, a pitch outside
// [0, 100], a variant ("+f3") espeak-ng-data does not have (espeak-ng itself ignores those silently). An
// unknown base voice is reported by espeak-ng when the first sentence is spoken.
Result<void> validateVoice(const align::Voice& voice);

struct Performance {
    static constexpr double kCurveRate = 240; // samples per second of every curve
    // A curve sample is neutral (1) when every lower-face weight (the first rig::kLowerFaceCount shapes:
    // speech and FACS mouth) is below this, and expressive (0) otherwise. The eye region does not count: a
    // blink or a raised brow leaves the mouth neutral. Between two samples neutralAt() interpolates.
    static constexpr float kNeutralThreshold = 0.05f;

    Identity identity;
    double duration = 0;                  // seconds
    std::vector<Weights> weights;         // one per curve sample, rig order, each in [0, 1]
    std::vector<float> neutral;           // one per curve sample: 1 neutral, 0 expressive (kNeutralThreshold)
    std::vector<glm::quat> head;          // one per curve sample: the head's rotation (IMU frame)
    std::vector<renderer::Gaze> gaze;     // one per curve sample: where the eyes look (synth/gaze.hpp)
    align::Audio audio;                   // espeak-ng's audio, placed at the sentences' times
    std::vector<align::Phoneme> phonemes; // onsets in the performance's time
    std::vector<Segment> segments;

    // Linear interpolation between curve samples; t clamped to [0, duration].
    Weights weightsAt(double t) const;
    float neutralAt(double t) const;
    glm::quat headAt(double t) const; // slerp
    renderer::Gaze gazeAt(double t) const;
    glm::vec3 angularVelocityAt(double t) const; // rad/s in the head frame, what the gyroscope reports
    std::size_t sampleCount() const { return weights.size(); }
};

// Performs `script` as `identity`. Errors name what could not be done: an unknown expression, a voice
// espeak-ng does not have, a sentence it cannot speak.
Result<Performance> perform(const Identity& identity, const Script& script);

} // namespace vkface::synth
