#include "synth/visemes.hpp"

#include "core/result.hpp"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <map>
#include <numbers>
#include <optional>

namespace vkface::synth {

namespace {

struct Target {
    std::string_view shape;
    float weight;
};

struct Entry {
    std::initializer_list<std::string_view> names;
    std::initializer_list<std::initializer_list<Target>> parts;
    float lips;
    float tongue;
};

constexpr float kVowelTongue = 0.4f;

// espeak-ng's English phonemes (en-us, en-gb and their accents), by sound. Vowels hold the lips and jaw
// and leave the tongue to the consonants; alveolars and velars hold the tongue and leave the lips; bilabials,
// labiodentals and w hold the lips hardest. Schwas and h are weak, so their neighbours show through.
// clang-format off
const std::initializer_list<Entry> kTable = {
    // Open and low vowels.
    {{"a"},            {{{"visemeAA", 0.65f}, {"visemeIH", 0.35f}, {"mouthStretchLeft", 0.25f}, {"mouthStretchRight", 0.25f}, {"tongueDown", 0.45f}}}, 1.0f, kVowelTongue},
    {{"aa", "A:", "A"}, {{{"visemeAA", 1.0f}, {"tongueDown", 0.65f}}}, 1.0f, kVowelTongue},
    {{"A@"},           {{{"visemeAA", 0.9f}, {"tongueDown", 0.55f}}}, 1.0f, kVowelTongue},
    {{"a#"},           {{{"visemeIH", 0.55f}, {"visemeAA", 0.15f}}}, 0.5f, kVowelTongue},
    {{"V"},            {{{"visemeAA", 0.6f}, {"visemeIH", 0.35f}, {"tongueDown", 0.3f}}}, 1.0f, kVowelTongue},
    {{"0"},            {{{"visemeAA", 0.75f}, {"visemeOH", 0.35f}, {"tongueDown", 0.4f}}}, 1.0f, kVowelTongue},
    // Rounded back vowels.
    {{"O2", "O"},      {{{"visemeOH", 0.6f}, {"visemeAA", 0.4f}}}, 1.0f, kVowelTongue},
    {{"O:", "O@"},     {{{"visemeOH", 0.9f}, {"mouthFunnel", 0.25f}}}, 1.0f, kVowelTongue},
    {{"o@", "o"},      {{{"visemeOH", 1.0f}, {"mouthPucker", 0.2f}}}, 1.0f, kVowelTongue},
    {{"u:", "u"},      {{{"mouthPucker", 1.0f}, {"mouthFunnel", 0.25f}}}, 1.5f, kVowelTongue},
    {{"U"},            {{{"mouthPucker", 0.55f}, {"visemeIH", 0.3f}}}, 1.0f, kVowelTongue},
    // Front vowels.
    {{"i:"},           {{{"visemeEE", 1.0f}, {"mouthStretchLeft", 0.2f}, {"mouthStretchRight", 0.2f}}}, 1.0f, kVowelTongue},
    {{"i"},            {{{"visemeEE", 0.7f}}}, 0.8f, kVowelTongue},
    {{"I"},            {{{"visemeIH", 0.75f}, {"visemeEE", 0.25f}}}, 1.0f, kVowelTongue},
    {{"I2"},           {{{"visemeIH", 0.6f}, {"visemeEE", 0.2f}}}, 0.7f, kVowelTongue},
    {{"I#"},           {{{"visemeIH", 0.55f}}}, 0.5f, kVowelTongue},
    {{"IR"},           {{{"visemeIH", 0.6f}, {"tongueCurlUp", 0.4f}}}, 1.0f, 1.0f},
    {{"E", "E2", "E3"}, {{{"visemeIH", 0.8f}, {"visemeAA", 0.2f}}}, 1.0f, kVowelTongue},
    {{"e"},            {{{"visemeIH", 0.8f}}}, 1.0f, kVowelTongue},
    // Central vowels: schwas are weak.
    {{"@", "@2"},      {{{"visemeIH", 0.45f}}}, 0.4f, kVowelTongue},
    {{"@5"},           {{{"visemeIH", 0.4f}, {"mouthPucker", 0.2f}}}, 0.4f, kVowelTongue},
    {{"@L"},           {{{"visemeIH", 0.35f}, {"tongueUp", 0.9f}}}, 0.5f, 1.5f},
    {{"3:", "VR", "3:r"}, {{{"visemeIH", 0.4f}, {"mouthPucker", 0.35f}, {"tongueCurlUp", 0.6f}}}, 1.0f, 1.2f},
    {{"3"},            {{{"visemeIH", 0.35f}, {"tongueCurlUp", 0.5f}}}, 0.5f, 1.0f},
    // Diphthongs: a glide from the first target to the second.
    {{"aI", "aI2", "aI3"}, {{{"visemeAA", 0.9f}, {"tongueDown", 0.4f}}, {{"visemeEE", 0.6f}, {"visemeIH", 0.2f}}}, 1.0f, kVowelTongue},
    {{"aI@"},          {{{"visemeAA", 0.9f}, {"tongueDown", 0.4f}}, {{"visemeIH", 0.6f}}}, 1.0f, kVowelTongue},
    {{"aU", "aU@"},    {{{"visemeAA", 0.85f}, {"tongueDown", 0.4f}}, {{"mouthPucker", 0.7f}, {"visemeOH", 0.3f}}}, 1.0f, kVowelTongue},
    {{"eI", "eI@"},    {{{"visemeIH", 0.7f}, {"visemeEE", 0.2f}}, {{"visemeEE", 0.7f}}}, 1.0f, kVowelTongue},
    {{"OI"},           {{{"visemeOH", 0.8f}, {"mouthPucker", 0.3f}}, {{"visemeEE", 0.6f}}}, 1.0f, kVowelTongue},
    {{"oU", "oU#", "@U"}, {{{"visemeOH", 0.85f}}, {{"mouthPucker", 0.6f}, {"visemeOH", 0.4f}}}, 1.0f, kVowelTongue},
    {{"e@"},           {{{"visemeIH", 0.85f}}, {{"visemeIH", 0.5f}, {"visemeAA", 0.2f}}}, 1.0f, kVowelTongue},
    {{"i@", "i@3", "I@"}, {{{"visemeEE", 0.8f}}, {{"visemeIH", 0.5f}}}, 1.0f, kVowelTongue},
    {{"U@"},           {{{"mouthPucker", 0.7f}, {"visemeIH", 0.2f}}, {{"visemeIH", 0.5f}}}, 1.0f, kVowelTongue},
    // Bilabials: the lips close and press.
    {{"p", "b"},       {{{"mouthClose", 1.0f}, {"mouthPressLeft", 0.5f}, {"mouthPressRight", 0.5f}}}, 3.0f, 0.2f},
    {{"m", "m-"},      {{{"mouthClose", 1.0f}, {"mouthPressLeft", 0.2f}, {"mouthPressRight", 0.2f}, {"mouthRollLower", 0.2f}}}, 3.0f, 0.2f},
    // Labiodentals, dentals, sibilants.
    {{"f", "v"},       {{{"visemeFF", 1.0f}}}, 2.5f, 0.2f},
    {{"T"},            {{{"tongueOut", 0.75f}, {"visemeIH", 0.2f}}}, 0.4f, 2.5f},
    {{"D"},            {{{"tongueOut", 0.6f}, {"visemeIH", 0.2f}}}, 0.4f, 2.5f},
    {{"s", "z"},       {{{"visemeSS", 1.0f}, {"tongueUp", 0.3f}}}, 1.5f, 1.5f},
    {{"S", "Z"},       {{{"visemeCH", 1.0f}}}, 2.0f, 1.0f},
    {{"tS", "dZ"},     {{{"tongueUp", 0.8f}, {"visemeCH", 0.5f}}, {{"visemeCH", 1.0f}}}, 2.0f, 1.5f},
    // Alveolars and velars: the tongue moves, the lips follow the vowels.
    {{"t", "d", "t#", "t2", "d#", "t[", "d[", "n", "n-", "N#"}, {{{"tongueUp", 0.9f}, {"visemeIH", 0.15f}}}, 0.25f, 2.0f},
    {{"l", "l-", "l/", "l/2", "L"}, {{{"tongueUp", 1.0f}, {"visemeIH", 0.25f}}}, 0.3f, 2.0f},
    {{"k", "g", "N", "x", "C"}, {{{"tongueBack", 0.9f}, {"visemeIH", 0.1f}}}, 0.25f, 2.0f},
    // Approximants.
    {{"r", "r-", "R", "r/", "*"}, {{{"tongueCurlUp", 0.85f}, {"mouthPucker", 0.35f}}}, 1.0f, 2.0f},
    {{"w", "w#", "W"}, {{{"mouthPucker", 0.95f}, {"mouthFunnel", 0.2f}}}, 2.5f, 0.3f},
    {{"j"},            {{{"visemeEE", 0.6f}, {"tongueUp", 0.3f}}}, 0.9f, 1.0f},
    {{";"},            {{{"visemeEE", 0.35f}}}, 0.3f, 0.3f},
    // Sounds with no visible target of their own: the neighbours show through.
    {{"h"},            {{{"visemeIH", 0.3f}}}, 0.15f, 0.15f},
    {{"?"},            {{}}, 0.1f, 0.1f},
};
// clang-format on

// Lips and jaw relax over this long into a pause; the background keeps every shape at rest when no gesture
// is active.
constexpr float kPauseDominance = 1.2f;
constexpr double kPauseRise = 0.15;
constexpr float kBackground = 0.05f;

// Rise and decay of a gesture's dominance (seconds): the rise is most of a short phoneme, at least kMinRise so
// that nothing jumps; the decay is the carry-over into the sounds that follow.
constexpr double kMinRise = 0.05;
constexpr double kMaxRise = 0.08;
constexpr double kLipDecay = 0.07;
constexpr double kTongueDecay = 0.06;
// The fastest a shape moves (full range per second): lips close over the whole range in 40 ms.
constexpr double kMaxSpeed = 25;

bool isContact(std::size_t shape) {
    static const std::array<std::optional<std::size_t>, 4> contacts = {
        rig::indexOf("mouthClose"), rig::indexOf("mouthPressLeft"), rig::indexOf("mouthPressRight"),
        rig::indexOf("tongueUp")};
    return std::find(contacts.begin(), contacts.end(), std::optional(shape)) != contacts.end();
}

VisemeTarget makeTarget(std::initializer_list<Target> targets, float lips, float tongue) {
    VisemeTarget t;
    t.lipDominance = lips;
    t.tongueDominance = tongue;
    for (const Target& target : targets) {
        const std::optional<std::size_t> index = rig::indexOf(target.shape);
        VKFACE_CHECK(index.has_value() && *index < rig::kSpeechCount);
        t.weights[*index] = target.weight;
    }
    return t;
}

const std::map<std::string, PhonemeGesture, std::less<>>& table() {
    static const std::map<std::string, PhonemeGesture, std::less<>> gestures = [] {
        std::map<std::string, PhonemeGesture, std::less<>> m;
        for (const Entry& e : kTable) {
            PhonemeGesture g;
            for (const auto& part : e.parts) {
                g.parts.push_back(makeTarget(part, e.lips, e.tongue));
            }
            for (std::string_view name : e.names) {
                VKFACE_CHECK(m.emplace(std::string(name), g).second);
            }
        }
        return m;
    }();
    return gestures;
}

bool isPauseName(std::string_view name) {
    return name.empty() || name[0] == '_';
}

// A raised cosine from 0 at x ≤ 0 to 1 at x ≥ 1: continuous with its slope, so no curve has a corner.
double ease(double x) {
    if (x <= 0) {
        return 0;
    }
    if (x >= 1) {
        return 1;
    }
    return 0.5 - 0.5 * std::cos(std::numbers::pi * x);
}

struct Gesture {
    double start = 0;
    double end = 0;
    double rise = 0;
    const VisemeTarget* target = nullptr; // null: the rest of a pause
    float lips = 0;
    float tongue = 0;
};

} // namespace

PhonemeGesture phonemeGesture(std::string_view name) {
    if (isPauseName(name)) {
        PhonemeGesture g;
        g.pause = true;
        return g;
    }
    const auto& m = table();
    if (auto it = m.find(name); it != m.end()) {
        return it->second;
    }
    // Stress and length marks and allophone digits: "t#" → "t", "aI3" → "aI".
    for (std::string_view stem = name; stem.size() > 1;) {
        stem.remove_suffix(1);
        if (auto it = m.find(stem); it != m.end()) {
            return it->second;
        }
    }
    constexpr std::string_view kVowelStarts = "aeiouAEIOUV03@";
    PhonemeGesture g = m.find(kVowelStarts.find(name[0]) != std::string_view::npos ? "@" : "h")->second;
    g.known = false;
    return g;
}

int primaryShape(std::string_view name) {
    const PhonemeGesture g = phonemeGesture(name);
    if (g.pause || g.parts.empty()) {
        return -1;
    }
    const SpeechWeights& w = g.parts.front().weights;
    const auto top = std::max_element(w.begin(), w.end());
    return *top >= 0.3f ? static_cast<int>(top - w.begin()) : -1;
}

std::vector<SpeechWeights> speechCurves(std::span<const TimedPhoneme> phonemes, std::size_t samples,
                                        const SpeechOptions& options) {
    VKFACE_CHECK(options.rate > 0);
    std::vector<PhonemeGesture> kept;
    kept.reserve(phonemes.size());
    std::vector<Gesture> gestures;
    for (const TimedPhoneme& p : phonemes) {
        VKFACE_CHECK(p.end >= p.onset);
        kept.push_back(phonemeGesture(p.name));
    }
    for (std::size_t k = 0; k < phonemes.size(); ++k) {
        const TimedPhoneme& p = phonemes[k];
        const PhonemeGesture& g = kept[k];
        const double length = p.end - p.onset;
        if (g.pause) {
            gestures.push_back({p.onset, p.end, kPauseRise, nullptr, kPauseDominance, kPauseDominance});
            continue;
        }
        const std::size_t parts = g.parts.size();
        for (std::size_t part = 0; part < parts; ++part) {
            const double start = p.onset + length * static_cast<double>(part) / static_cast<double>(parts);
            const double end = p.onset + length * static_cast<double>(part + 1) / static_cast<double>(parts);
            const double rise = std::clamp(0.8 * (end - start), kMinRise, kMaxRise);
            const VisemeTarget& t = g.parts[part];
            gestures.push_back({start, end, rise, &t, t.lipDominance, t.tongueDominance});
        }
    }
    std::sort(gestures.begin(), gestures.end(), [](const Gesture& a, const Gesture& b) { return a.start < b.start; });

    // latestEnd[g]: the last end among gestures [0, g], so the loop below skips only gestures long decayed.
    std::vector<double> latestEnd(gestures.size());
    for (std::size_t g = 0; g < gestures.size(); ++g) {
        latestEnd[g] = std::max(gestures[g].end, g == 0 ? gestures[g].end : latestEnd[g - 1]);
    }
    std::vector<SpeechWeights> out(samples, SpeechWeights{});
    const double decay = std::max(kLipDecay, kTongueDecay);
    std::size_t first = 0; // gestures before this one have decayed completely
    const double maxStep = kMaxSpeed / options.rate;
    std::array<double, rig::kSpeechCount> position{};
    for (std::size_t i = 0; i < samples; ++i) {
        const double t = static_cast<double>(i) / options.rate;
        while (first < gestures.size() && latestEnd[first] + decay < t) {
            ++first;
        }
        std::array<double, rig::kSpeechCount> sum{}, weight{};
        for (std::size_t g = first; g < gestures.size() && gestures[g].start < t; ++g) {
            const Gesture& gesture = gestures[g];
            const double rising = ease((t - gesture.start) / gesture.rise);
            const double lipActivity = rising * (1 - ease((t - gesture.end) / kLipDecay));
            const double tongueActivity = rising * (1 - ease((t - gesture.end) / kTongueDecay));
            for (std::size_t s = 0; s < rig::kSpeechCount; ++s) {
                const bool tongue = rig::shapes()[s].group == rig::Group::Tongue;
                const double d = tongue ? gesture.tongue * tongueActivity : gesture.lips * lipActivity;
                if (d <= 0) {
                    continue;
                }
                weight[s] += d;
                sum[s] += d * (gesture.target ? gesture.target->weights[s] : 0.0f);
            }
        }
        for (std::size_t s = 0; s < rig::kSpeechCount; ++s) {
            const double goal = sum[s] / (kBackground + weight[s]);
            // The articulators move at a bounded speed: where a strong gesture takes over from a weak one within a
            // few milliseconds the shape follows at kMaxSpeed, and elsewhere it follows the blend exactly.
            position[s] += std::clamp(goal - position[s], -maxStep, maxStep);
            double w = position[s];
            if (!isContact(s)) {
                w *= options.articulation;
            }
            out[i][s] = static_cast<float>(std::clamp(w, 0.0, 1.0));
        }
    }
    return out;
}

} // namespace vkface::synth
