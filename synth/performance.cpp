// A script performed as an identity: the timeline (neutral gaps, sentences, expressions), the speech from
// espeak-ng, the expressions' envelopes, blinks, head motion and the audio track, and the curves of all of it.
#include "synth/performance.hpp"

#include "synth/expressions.hpp"
#include "synth/gaze.hpp"
#include "synth/random.hpp"
#include "synth/speech.hpp"
#include "synth/visemes.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <numbers>

namespace vkface::synth {

namespace {

constexpr std::uint64_t kTimelineStream = 21;
constexpr std::uint64_t kBlinkStream = 22;
constexpr std::uint64_t kHeadStream = 23;
constexpr std::uint64_t kGazeStream = 24;

constexpr double kMaxItemSeconds = 600;
// espeak-ng's output rate, and so the audio track's.
constexpr int kAudioRate = 22050;
constexpr double kAudioRateHz = kAudioRate;

// Speech articulation varies less between people than expressions do: the sounds must still be made.
float articulationOf(float expressiveness) {
    return 1.0f + 0.35f * (expressiveness - 1.0f);
}

std::uint64_t scriptHash(const Script& script) {
    std::uint64_t h = 1469598103934665603ULL;
    const auto add = [&](const void* data, std::size_t size) {
        const auto* bytes = static_cast<const unsigned char*>(data);
        for (std::size_t k = 0; k < size; ++k) {
            h = (h ^ bytes[k]) * 1099511628211ULL;
        }
    };
    for (const ScriptItem& item : script.items) {
        const auto kind = static_cast<int>(item.kind);
        add(&kind, sizeof kind);
        add(item.text.data(), item.text.size() + 1);
        add(&item.seconds, sizeof item.seconds);
        add(item.overlay.data(), item.overlay.size() + 1);
    }
    return h;
}

std::string validNames() {
    std::string list;
    for (const std::string& name : expressionNames()) {
        list += (list.empty() ? "" : ", ") + name;
    }
    return list;
}

Result<const Expression*> expressionOf(std::string_view name, std::size_t item) {
    const Expression* e = findExpression(name);
    if (e == nullptr) {
        return makeError(
            fmt::format("script item {}: no expression '{}'; the expressions are: {}", item + 1, name, validNames()));
    }
    return e;
}

bool hasWords(const align::SpokenSentence& s) {
    return std::any_of(s.phonemes.begin(), s.phonemes.end(),
                       [](const align::Phoneme& p) { return !p.name.empty() && p.name[0] != '_'; });
}

struct PlacedExpression {
    const Expression* expression = nullptr;
    Envelope envelope;
    float amplitude = 1;
};

struct Blink {
    double start = 0;
    double close = 0; // seconds to close
    double open = 0;  // seconds to open again
    float depth = 1;
    bool left = true;
    bool right = true;

    double at(double t) const {
        const double x = t - start;
        if (x <= 0 || x >= close + open) {
            return 0;
        }
        const auto ease = [](double u) { return 0.5 - 0.5 * std::cos(std::numbers::pi * u); };
        return depth * (x < close ? ease(x / close) : 1 - ease((x - close) / open));
    }
};

// Blinks as a renewal process at the subject's rate: a refractory 0.4 s, then exponential waiting; most last
// 100-200 ms, a few up to 400 ms; one in twenty closes one eye only or mostly.
std::vector<Blink> blinks(const Identity& identity, double duration, std::uint64_t seed) {
    Random rng(seed);
    const double mean = 60.0 / std::max(identity.blinksPerMinute, 1.0f);
    constexpr double kRefractory = 0.4;
    std::vector<Blink> out;
    for (double t = rng.uniform(0.2, mean);; t += kRefractory + rng.exponential(std::max(mean - kRefractory, 0.1))) {
        Blink b;
        const double length = 0.1 + 0.3 * std::pow(rng.uniform(), 2.0);
        b.start = t;
        b.close = 0.35 * length;
        b.open = 0.65 * length;
        b.depth = rng.chance(0.85) ? 1.0f : rng.uniformf(0.6f, 0.95f);
        if (rng.chance(0.05)) {
            (rng.chance(0.5) ? b.left : b.right) = false;
        }
        if (b.start + b.close + b.open > duration) {
            break;
        }
        out.push_back(b);
    }
    return out;
}

// Head motion: a few slow sinusoids about each axis, a few degrees in all (yaw most, roll least).
struct HeadMotion {
    std::array<std::array<double, 3>, 3> amplitude{}, frequency{}, phase{}; // [axis][component]

    explicit HeadMotion(std::uint64_t seed, double tempo) {
        Random rng(seed);
        constexpr std::array<double, 3> kDegrees = {3.0, 4.0, 1.5}; // pitch (x), yaw (y), roll (z)
        constexpr std::array<double, 3> kShare = {0.6, 0.3, 0.15};
        for (std::size_t axis = 0; axis < 3; ++axis) {
            for (std::size_t c = 0; c < 3; ++c) {
                amplitude[axis][c] = glm::radians(kDegrees[axis]) * kShare[c] * rng.uniform(0.5, 1.0);
                frequency[axis][c] = tempo * rng.uniform(0.04, 0.12) * static_cast<double>(c + 1);
                phase[axis][c] = rng.uniform(0, 2 * std::numbers::pi);
            }
        }
    }
    glm::quat at(double t) const {
        std::array<double, 3> angle{};
        for (std::size_t axis = 0; axis < 3; ++axis) {
            for (std::size_t c = 0; c < 3; ++c) {
                angle[axis] +=
                    amplitude[axis][c] * std::sin(2 * std::numbers::pi * frequency[axis][c] * t + phase[axis][c]);
            }
        }
        return glm::normalize(glm::angleAxis(static_cast<float>(angle[1]), glm::vec3(0, 1, 0)) *
                              glm::angleAxis(static_cast<float>(angle[0]), glm::vec3(1, 0, 0)) *
                              glm::angleAxis(static_cast<float>(angle[2]), glm::vec3(0, 0, 1)));
    }
};

struct Timeline {
    double duration = 0;
    std::vector<Segment> segments;
    std::vector<TimedPhoneme> phonemes;
    std::vector<PlacedExpression> expressions;
    std::vector<std::pair<std::size_t, std::size_t>> audio; // (spoken sentence, first sample)
};

} // namespace

Result<Performance> perform(const Identity& identity, const Script& script) {
    VKFACE_TRY(validateVoice(identity.voice));
    if (!(identity.tempo >= 0.25 && identity.tempo <= 4)) {
        return makeError(fmt::format("identity {}: tempo {} is outside [0.25, 4]", identity.seed, identity.tempo));
    }
    if (!(identity.expressiveness >= 0 && identity.expressiveness <= 2)) {
        return makeError(
            fmt::format("identity {}: expressiveness {} is outside [0, 2]", identity.seed, identity.expressiveness));
    }
    // Check every item before speaking any.
    for (std::size_t k = 0; k < script.items.size(); ++k) {
        const ScriptItem& item = script.items[k];
        if (!(item.seconds >= 0 && item.seconds <= kMaxItemSeconds)) {
            return makeError(
                fmt::format("script item {}: {} seconds is outside [0, {}]", k + 1, item.seconds, kMaxItemSeconds));
        }
        if (item.kind == SegmentKind::Expression || item.kind == SegmentKind::EyeExpression) {
            VKFACE_TRY(expressionOf(item.text, k));
        }
        if (!item.overlay.empty()) {
            if (item.kind != SegmentKind::Sentence && item.kind != SegmentKind::Expression &&
                item.kind != SegmentKind::EyeExpression) {
                return makeError(fmt::format("script item {}: a neutral stretch cannot have an overlay ('{}')", k + 1,
                                             item.overlay));
            }
            VKFACE_TRY(expressionOf(item.overlay, k));
        }
    }

    std::vector<align::SpokenSentence> spoken;
    for (std::size_t k = 0; k < script.items.size(); ++k) {
        const ScriptItem& item = script.items[k];
        if (item.kind != SegmentKind::Sentence) {
            continue;
        }
        Result<align::SpokenSentence> s = speakFresh(item.text, identity.voice);
        if (!s) {
            return std::move(s).error().context(fmt::format("script item {}", k + 1));
        }
        if (!hasWords(s.value())) {
            return makeError(fmt::format("script item {}: espeak-ng found nothing to say in \"{}\": a sentence needs "
                                         "words it can pronounce",
                                         k + 1, item.text));
        }
        if (s->audio.sampleRate != kAudioRate) {
            return makeError(fmt::format("espeak-ng synthesizes at {} Hz; the performance's audio track is {} Hz",
                                         s->audio.sampleRate, kAudioRateHz));
        }
        spoken.push_back(std::move(s).value());
    }
    if (spoken.empty()) {
        // An unknown voice is still an error when the script has nothing to say.
        VKFACE_TRY(speakFresh("a", identity.voice));
    }

    const double tempo = identity.tempo;
    const auto scaleOf = [&](const Expression& e) {
        return e.region == ExpressionRegion::SpeechPose ? articulationOf(identity.expressiveness)
                                                        : identity.expressiveness;
    };
    const std::uint64_t hash = scriptHash(script);
    Random rng(derive(identity.seed, {hash, kTimelineStream}));
    Timeline line;
    double t = rng.uniform(0.8, 1.4) / tempo;
    line.segments.push_back({SegmentKind::Neutral, "", 0, t, ""});
    std::size_t sentence = 0;
    for (std::size_t k = 0; k < script.items.size(); ++k) {
        const ScriptItem& item = script.items[k];
        if (k > 0) {
            const double gap = rng.uniform(0.4, 1.0) / tempo;
            line.segments.push_back({SegmentKind::Neutral, "", t, t + gap, ""});
            t += gap;
        }
        switch (item.kind) {
        case SegmentKind::Neutral: {
            const double length = item.seconds > 0 ? item.seconds : rng.uniform(1.2, 2.2) / tempo;
            line.segments.push_back({SegmentKind::Neutral, "", t, t + length, ""});
            t += length;
            break;
        }
        case SegmentKind::Sentence: {
            const align::SpokenSentence& s = spoken[sentence];
            const auto first = static_cast<std::size_t>(std::llround(t * kAudioRateHz));
            const double start = static_cast<double>(first) / kAudioRateHz;
            const double end = start + s.audio.duration();
            line.audio.emplace_back(sentence, first);
            for (std::size_t p = 0; p < s.phonemes.size(); ++p) {
                const double onset = start + s.phonemes[p].onset;
                const double next = p + 1 < s.phonemes.size() ? start + s.phonemes[p + 1].onset : end;
                line.phonemes.push_back({s.phonemes[p].name, onset, std::max(onset, next)});
            }
            line.segments.push_back({SegmentKind::Sentence, item.text, start, end, item.overlay});
            t = end;
            if (!item.overlay.empty()) {
                PlacedExpression e;
                e.expression = findExpression(item.overlay);
                e.envelope.attack = rng.uniform(0.3, 0.5) / tempo;
                e.envelope.start = start - 0.6 * e.envelope.attack;
                e.envelope.hold = end - start - 0.4 * e.envelope.attack;
                e.envelope.release = rng.uniform(0.3, 0.6) / tempo;
                e.envelope.wobblePeriod = rng.uniform(1.2, 2.5);
                e.amplitude = identity.expressiveness * rng.uniformf(0.7f, 0.95f);
                t = std::max(t, e.envelope.end());
                line.expressions.push_back(e);
            }
            ++sentence;
            break;
        }
        case SegmentKind::Expression:
        case SegmentKind::EyeExpression: {
            PlacedExpression e;
            e.expression = findExpression(item.text);
            e.envelope.start = t;
            e.envelope.attack = rng.uniform(0.25, 0.5) / tempo;
            e.envelope.hold = item.seconds > 0 ? item.seconds : rng.uniform(0.9, 1.4) / tempo;
            e.envelope.release = rng.uniform(0.3, 0.6) / tempo;
            e.envelope.wobblePeriod = rng.uniform(1.2, 2.5);
            e.amplitude = scaleOf(*e.expression) * rng.uniformf(0.9f, 1.05f);
            const SegmentKind kind =
                e.expression->region == ExpressionRegion::Eye ? SegmentKind::EyeExpression : SegmentKind::Expression;
            line.segments.push_back({kind, item.text, t, e.envelope.end(), item.overlay});
            t = e.envelope.end();
            line.expressions.push_back(e);
            if (!item.overlay.empty()) {
                // Held with the item, a little out of step with it, as two muscles are.
                PlacedExpression o = e;
                o.expression = findExpression(item.overlay);
                const double lag = rng.uniform(0.0, 0.15) / tempo;
                o.envelope.start += lag;
                o.envelope.hold = std::max(0.2, o.envelope.hold - lag - rng.uniform(0.0, 0.15) / tempo);
                o.amplitude = scaleOf(*o.expression) * rng.uniformf(0.9f, 1.05f);
                line.expressions.push_back(o);
            }
            break;
        }
        }
    }
    const double tail = rng.uniform(0.8, 1.2) / tempo;
    line.segments.push_back({SegmentKind::Neutral, "", t, t + tail, ""});
    line.duration = t + tail;

    Performance out;
    out.identity = identity;
    out.duration = line.duration;
    const auto samples = static_cast<std::size_t>(std::floor(line.duration * Performance::kCurveRate)) + 1;
    const std::vector<SpeechWeights> speech =
        speechCurves(line.phonemes, samples,
                     {.rate = Performance::kCurveRate, .articulation = articulationOf(identity.expressiveness)});

    // Layers combine as 1 − Π(1 − w): each one's weight shows, none pushes past 1, and where two move the
    // same shape (a pucker held while saying "oo") the stronger wins with a little more.
    std::vector<Weights> rest(samples);
    for (Weights& w : rest) {
        w.fill(1.0f);
    }
    const auto sampleOf = [&](double time) {
        return std::clamp<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(std::floor(time * Performance::kCurveRate)), 0,
                                          static_cast<std::ptrdiff_t>(samples));
    };
    for (const PlacedExpression& e : line.expressions) {
        for (std::ptrdiff_t i = sampleOf(e.envelope.start);
             i < std::min<std::ptrdiff_t>(sampleOf(e.envelope.end()) + 2, static_cast<std::ptrdiff_t>(samples)); ++i) {
            const double level = e.amplitude * e.envelope.at(static_cast<double>(i) / Performance::kCurveRate);
            for (const auto& [shape, weight] : e.expression->targets) {
                rest[static_cast<std::size_t>(i)][shape] *=
                    static_cast<float>(1 - std::clamp(level * weight, 0.0, 1.0));
            }
        }
    }
    const std::size_t blinkLeft = *rig::indexOf("eyeBlinkLeft");
    const std::size_t blinkRight = *rig::indexOf("eyeBlinkRight");
    for (const Blink& b : blinks(identity, line.duration, derive(identity.seed, {hash, kBlinkStream}))) {
        for (std::ptrdiff_t i = sampleOf(b.start);
             i <
             std::min<std::ptrdiff_t>(sampleOf(b.start + b.close + b.open) + 2, static_cast<std::ptrdiff_t>(samples));
             ++i) {
            const auto level = static_cast<float>(b.at(static_cast<double>(i) / Performance::kCurveRate));
            Weights& w = rest[static_cast<std::size_t>(i)];
            w[blinkLeft] *= b.left ? 1 - level : 1 - 0.3f * level;
            w[blinkRight] *= b.right ? 1 - level : 1 - 0.3f * level;
        }
    }
    out.weights.resize(samples);
    out.neutral.resize(samples);
    for (std::size_t i = 0; i < samples; ++i) {
        float lower = 0;
        for (std::size_t s = 0; s < rig::kShapeCount; ++s) {
            const float other = s < rig::kSpeechCount ? speech[i][s] : 0.0f;
            const float w = std::clamp(1 - (1 - other) * rest[i][s], 0.0f, 1.0f);
            out.weights[i][s] = w;
            if (s < rig::kLowerFaceCount) {
                lower = std::max(lower, w);
            }
        }
        out.neutral[i] = lower < Performance::kNeutralThreshold ? 1.0f : 0.0f;
    }

    const HeadMotion head(derive(identity.seed, {hash, kHeadStream}), tempo);
    out.head.resize(samples);
    for (std::size_t i = 0; i < samples; ++i) {
        out.head[i] = head.at(static_cast<double>(i) / Performance::kCurveRate);
    }
    out.gaze = gazeCurve(derive(identity.seed, {hash, kGazeStream}), line.duration, tempo, Performance::kCurveRate);
    out.gaze.resize(samples, out.gaze.back());

    out.audio.sampleRate = kAudioRate;
    out.audio.samples.assign(static_cast<std::size_t>(std::ceil(line.duration * kAudioRateHz)), 0.0f);
    for (const auto& [index, first] : line.audio) {
        const std::vector<float>& clip = spoken[index].audio.samples;
        const std::size_t n =
            std::min(clip.size(), out.audio.samples.size() - std::min(first, out.audio.samples.size()));
        std::copy_n(clip.begin(), n, out.audio.samples.begin() + static_cast<std::ptrdiff_t>(first));
    }
    out.phonemes.reserve(line.phonemes.size());
    for (const TimedPhoneme& p : line.phonemes) {
        out.phonemes.push_back({p.name, p.onset});
    }
    out.segments = std::move(line.segments);
    return out;
}

Weights Performance::weightsAt(double t) const {
    VKFACE_CHECK(!weights.empty());
    const double x = std::clamp(t, 0.0, duration) * kCurveRate;
    const auto i = std::min(static_cast<std::size_t>(x), weights.size() - 1);
    if (i + 1 >= weights.size()) {
        return weights.back();
    }
    const auto f = static_cast<float>(x - static_cast<double>(i));
    Weights w;
    for (std::size_t s = 0; s < rig::kShapeCount; ++s) {
        w[s] = weights[i][s] + f * (weights[i + 1][s] - weights[i][s]);
    }
    return w;
}

float Performance::neutralAt(double t) const {
    VKFACE_CHECK(!neutral.empty());
    const double x = std::clamp(t, 0.0, duration) * kCurveRate;
    const auto i = std::min(static_cast<std::size_t>(x), neutral.size() - 1);
    if (i + 1 >= neutral.size()) {
        return neutral.back();
    }
    const auto f = static_cast<float>(x - static_cast<double>(i));
    return neutral[i] + f * (neutral[i + 1] - neutral[i]);
}

glm::quat Performance::headAt(double t) const {
    VKFACE_CHECK(!head.empty());
    const double x = std::clamp(t, 0.0, duration) * kCurveRate;
    const auto i = std::min(static_cast<std::size_t>(x), head.size() - 1);
    if (i + 1 >= head.size()) {
        return head.back();
    }
    return glm::slerp(head[i], head[i + 1], static_cast<float>(x - static_cast<double>(i)));
}

renderer::Gaze Performance::gazeAt(double t) const {
    VKFACE_CHECK(!gaze.empty());
    const double x = std::clamp(t, 0.0, duration) * kCurveRate;
    const auto i = std::min(static_cast<std::size_t>(x), gaze.size() - 1);
    if (i + 1 >= gaze.size()) {
        return gaze.back();
    }
    const auto u = static_cast<float>(x - static_cast<double>(i));
    return {gaze[i].yaw + u * (gaze[i + 1].yaw - gaze[i].yaw), gaze[i].pitch + u * (gaze[i + 1].pitch - gaze[i].pitch)};
}

glm::vec3 Performance::angularVelocityAt(double t) const {
    VKFACE_CHECK(!head.empty());
    if (head.size() < 2) {
        return glm::vec3(0.0f);
    }
    // Between samples i and i + 1 the slerp turns at a constant rate, in the head's frame log(q_i⁻¹ q_i+1) / Δt;
    // the rates of neighbouring intervals are blended about the intervals' middles, so the gyroscope's
    // reading is continuous.
    const auto rate = [&](std::size_t i) {
        glm::quat d = glm::inverse(head[i]) * head[i + 1];
        if (d.w < 0) {
            d = -d;
        }
        const glm::vec3 v(d.x, d.y, d.z);
        const float s = glm::length(v);
        if (s < 1e-12f) {
            return glm::vec3(0.0f);
        }
        const float angle = 2.0f * std::atan2(s, d.w);
        return v / s * angle * static_cast<float>(kCurveRate);
    };
    const double u = std::clamp(t, 0.0, duration) * kCurveRate - 0.5;
    const std::size_t last = head.size() - 2;
    if (u <= 0) {
        return rate(0);
    }
    const auto j = static_cast<std::size_t>(u);
    if (j >= last) {
        return rate(last);
    }
    const auto f = static_cast<float>(u - static_cast<double>(j));
    return (1 - f) * rate(j) + f * rate(j + 1);
}

} // namespace vkface::synth
