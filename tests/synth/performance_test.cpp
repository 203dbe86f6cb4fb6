// The synthetic user's performances: determinism, audio and labels in agreement, weights in range and
// smooth, head motion as the gyroscope sees it, neutral labels, and the errors of bad scripts and voices.
#include "synth/expressions.hpp"
#include "synth/performance.hpp"
#include "synth/speech.hpp"
#include "synth/visemes.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace vkface::synth {
namespace {

const std::vector<std::string> kSentences = {
    "The birch canoe slid on the smooth planks.",
    "Glue the sheet to the dark blue background.",
    "Rice is often served in round bowls.",
    "The juice of lemons makes fine punch.",
};

Identity subject(std::uint32_t index) {
    return Identity::random(identitySeed(Split::Training, index));
}

Performance performOrDie(const Identity& identity, const Script& script) {
    Result<Performance> p = perform(identity, script);
    EXPECT_TRUE(p) << (p ? "" : p.error().message);
    return p ? std::move(p).value() : Performance{};
}

Script sentences(std::initializer_list<std::size_t> which, std::string overlay = {}) {
    Script s;
    for (std::size_t k : which) {
        s.items.push_back({.kind = SegmentKind::Sentence, .text = kSentences[k], .seconds = 0, .overlay = overlay});
    }
    return s;
}

template <typename T>
bool sameBytes(const std::vector<T>& a, const std::vector<T>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

TEST(Performance, SameIdentityAndScriptGiveTheSameBytes) {
    const Script script = Script::protocol({kSentences[0], kSentences[1]}, 7, 1);
    const Performance a = performOrDie(subject(3), script);
    const Performance b = performOrDie(subject(3), script);
    ASSERT_GT(a.sampleCount(), 1000u);
    EXPECT_TRUE(sameBytes(a.weights, b.weights));
    EXPECT_TRUE(sameBytes(a.neutral, b.neutral));
    EXPECT_TRUE(sameBytes(a.head, b.head));
    EXPECT_TRUE(sameBytes(a.audio.samples, b.audio.samples));
    // Another subject performs the same script differently.
    const Performance c = performOrDie(subject(4), script);
    EXPECT_FALSE(sameBytes(a.weights, c.weights));
}

TEST(Performance, EachVisemeRisesWithinAFrameOfItsPhoneme) {
    const Performance p = performOrDie(subject(1), sentences({0, 1, 2, 3}));
    constexpr double kFrame = 1.0 / 30;
    constexpr float kRest = 0.02f;
    constexpr float kVisible = 0.1f;
    std::size_t checked = 0, spoken = 0;
    for (const align::Phoneme& ph : p.phonemes) {
        const int shape = primaryShape(ph.name);
        if (shape < 0) {
            continue;
        }
        ++spoken;
        const auto s = static_cast<std::size_t>(shape);
        // Only where the shape is at rest for a frame before the onset can its own rise be seen.
        bool atRest = true;
        for (double t = ph.onset - kFrame; t <= ph.onset; t += 1.0 / Performance::kCurveRate) {
            atRest = atRest && p.weightsAt(t)[s] <= kRest;
        }
        // A weak sound (a schwa between strong consonants) may never show its own shape: no onset to see.
        float peak = 0;
        for (double t = ph.onset; t <= ph.onset + 0.15; t += 1.0 / Performance::kCurveRate) {
            peak = std::max(peak, p.weightsAt(t)[s]);
        }
        if (!atRest || peak < kVisible) {
            continue;
        }
        ++checked;
        double rise = -1;
        for (double t = ph.onset; t <= ph.onset + 0.2; t += 0.001) {
            if (p.weightsAt(t)[s] > kRest) {
                rise = t;
                break;
            }
        }
        EXPECT_GE(rise, ph.onset) << ph.name << " at " << ph.onset << " never moves " << rig::shapes()[s].name;
        EXPECT_LE(rise - ph.onset, kFrame)
            << ph.name << " at " << ph.onset << ": " << rig::shapes()[s].name << " rises at " << rise;
    }
    EXPECT_GT(spoken, 60u);
    EXPECT_GT(checked, spoken / 3) << "too few phonemes start from rest to check";
}

TEST(Performance, PhonemesAndAudioAreEspeakNgsOwnPlacedAtTheSentence) {
    const Identity id = subject(2);
    const Performance p = performOrDie(id, sentences({1, 2}));
    std::vector<Segment> said;
    std::copy_if(p.segments.begin(), p.segments.end(), std::back_inserter(said),
                 [](const Segment& s) { return s.kind == SegmentKind::Sentence; });
    ASSERT_EQ(said.size(), 2u);
    EXPECT_EQ(p.audio.sampleRate, 22050);
    std::size_t next = 0;
    for (const Segment& seg : said) {
        Result<align::SpokenSentence> s = speakFresh(seg.label, id.voice);
        ASSERT_TRUE(s);
        const auto first = static_cast<std::size_t>(std::llround(seg.start * 22050));
        ASSERT_LE(first + s->audio.samples.size(), p.audio.samples.size());
        EXPECT_TRUE(std::equal(s->audio.samples.begin(), s->audio.samples.end(), p.audio.samples.begin() + first));
        for (const align::Phoneme& ph : s->phonemes) {
            ASSERT_LT(next, p.phonemes.size());
            EXPECT_EQ(p.phonemes[next].name, ph.name);
            EXPECT_NEAR(p.phonemes[next].onset, seg.start + ph.onset, 1e-9);
            ++next;
        }
    }
    EXPECT_EQ(next, p.phonemes.size());
    // Silence between the sentences.
    const auto gapStart = static_cast<std::size_t>(said[0].end * 22050) + 10;
    const auto gapEnd = static_cast<std::size_t>(said[1].start * 22050) - 10;
    ASSERT_LT(gapStart, gapEnd);
    EXPECT_TRUE(std::all_of(p.audio.samples.begin() + gapStart, p.audio.samples.begin() + gapEnd,
                            [](float v) { return v == 0.0f; }));
}

TEST(Performance, WeightsStayInRangeAndChangeSmoothly) {
    const Performance p = performOrDie(subject(5), Script::protocol({kSentences[0], kSentences[3]}, 2, 1));
    // A full swing of any shape takes at least 5 curve samples (21 ms): no step anywhere.
    constexpr float kMaxStep = 0.2f;
    float largest = 0;
    std::size_t where = 0, which = 0;
    for (std::size_t i = 0; i < p.sampleCount(); ++i) {
        for (std::size_t s = 0; s < rig::kShapeCount; ++s) {
            ASSERT_GE(p.weights[i][s], 0.0f);
            ASSERT_LE(p.weights[i][s], 1.0f);
            const float step = i > 0 ? std::abs(p.weights[i][s] - p.weights[i - 1][s]) : 0.0f;
            if (step > largest) {
                largest = step;
                where = i;
                which = s;
            }
        }
    }
    EXPECT_LE(largest, kMaxStep) << rig::shapes()[which].name << " at "
                                 << static_cast<double>(where) / Performance::kCurveRate << " s";
    EXPECT_GT(largest, 0.01f); // something moves
}

TEST(Performance, GyroscopeAgreesWithTheHeadsRotation) {
    const Performance p = performOrDie(subject(6), sentences({0}));
    constexpr double h = 0.004;
    double largestRate = 0, largestError = 0, largestAngle = 0;
    for (double t = 0.05; t < p.duration - 0.05; t += 0.0371) {
        glm::quat d = glm::inverse(p.headAt(t - h)) * p.headAt(t + h);
        if (d.w < 0) {
            d = -d;
        }
        const glm::vec3 fd = 2.0f * glm::vec3(d.x, d.y, d.z) / static_cast<float>(2 * h);
        const glm::vec3 gyro = p.angularVelocityAt(t);
        largestRate = std::max(largestRate, static_cast<double>(glm::length(gyro)));
        largestError = std::max(largestError, static_cast<double>(glm::length(gyro - fd)));
        largestAngle = std::max(largestAngle, static_cast<double>(glm::angle(p.headAt(t))));
    }
    EXPECT_GT(largestRate, 0.005);                      // the head moves ...
    EXPECT_LT(largestAngle, glm::radians(12.0));        // ... a few degrees
    EXPECT_LT(largestError, 0.01 * largestRate + 1e-4); // and the gyroscope says how fast
}

TEST(Performance, NeutralLabelsTheLowerFaceAtRest) {
    Script script;
    script.items.push_back({.kind = SegmentKind::Neutral, .text = {}, .seconds = 20, .overlay = {}});
    script.items.push_back({.kind = SegmentKind::Expression, .text = "smile", .seconds = 1.5, .overlay = {}});
    Identity id = subject(7);
    id.blinksPerMinute = 25;
    const Performance p = performOrDie(id, script);
    const Segment* hold = nullptr;
    const Segment* smile = nullptr;
    for (const Segment& s : p.segments) {
        hold = s.kind == SegmentKind::Neutral && s.end - s.start >= 20 ? &s : hold;
        smile = s.kind == SegmentKind::Expression ? &s : smile;
    }
    ASSERT_TRUE(hold && smile);
    const std::size_t blink = *rig::indexOf("eyeBlinkLeft");
    std::size_t blinking = 0;
    for (double t = hold->start; t < hold->end; t += 0.01) {
        EXPECT_EQ(p.neutralAt(t), 1.0f) << t;
        blinking += p.weightsAt(t)[blink] > 0.5f ? 1 : 0;
    }
    EXPECT_GT(blinking, 0u) << "no blink in 20 s";
    const double middle = 0.5 * (smile->start + smile->end);
    EXPECT_EQ(p.neutralAt(middle), 0.0f);
    EXPECT_GT(p.weightsAt(middle)[*rig::indexOf("mouthSmileLeft")], 0.5f * id.expressiveness);
    // The definition, sample by sample.
    for (std::size_t i = 0; i < p.sampleCount(); ++i) {
        const float lower = *std::max_element(p.weights[i].begin(), p.weights[i].begin() + rig::kLowerFaceCount);
        ASSERT_EQ(p.neutral[i], lower < Performance::kNeutralThreshold ? 1.0f : 0.0f);
    }
}

TEST(Performance, SmilesWhileTalking) {
    const Performance p = performOrDie(subject(8), sentences({2}, "smile"));
    const auto seg = std::find_if(p.segments.begin(), p.segments.end(),
                                  [](const Segment& s) { return s.kind == SegmentKind::Sentence; });
    ASSERT_NE(seg, p.segments.end());
    const double middle = 0.5 * (seg->start + seg->end);
    const Weights w = p.weightsAt(middle);
    EXPECT_GT(w[*rig::indexOf("mouthSmileLeft")], 0.3f);
    float speech = 0;
    for (double t = seg->start; t < seg->end; t += 0.01) {
        speech = std::max(speech, p.weightsAt(t)[*rig::indexOf("visemeAA")]);
    }
    EXPECT_GT(speech, 0.4f);
}

TEST(Performance, ErrorsNameWhatIsWrong) {
    Identity id = subject(9);
    id.voice.name = "en-xx";
    Result<Performance> p = perform(id, sentences({0}));
    ASSERT_FALSE(p);
    EXPECT_NE(p.error().message.find("en-xx"), std::string::npos) << p.error().message;
    EXPECT_NE(p.error().message.find("--voices"), std::string::npos) << p.error().message;
    // Even with nothing to say.
    EXPECT_FALSE(perform(id, Script{}));

    id.voice.name = "en-us+nobody";
    p = perform(id, sentences({0}));
    ASSERT_FALSE(p);
    EXPECT_NE(p.error().message.find("nobody"), std::string::npos) << p.error().message;
    EXPECT_NE(p.error().message.find("--voices=variant"), std::string::npos) << p.error().message;

    id = subject(9);
    for (const std::string text : {"", "  ...  ", "?!"}) {
        Script s;
        s.items.push_back({.kind = SegmentKind::Sentence, .text = text, .seconds = 0, .overlay = {}});
        p = perform(id, s);
        ASSERT_FALSE(p) << "'" << text << "'";
        EXPECT_NE(p.error().message.find("nothing to say"), std::string::npos) << p.error().message;
    }

    Script s;
    s.items.push_back({.kind = SegmentKind::Expression, .text = "smirk", .seconds = 0, .overlay = {}});
    p = perform(id, s);
    ASSERT_FALSE(p);
    EXPECT_NE(p.error().message.find("smirk"), std::string::npos);
    EXPECT_NE(p.error().message.find("cheekPuff"), std::string::npos) << "lists the valid ones";
    p = perform(id, sentences({0}, "smirk"));
    ASSERT_FALSE(p);
    EXPECT_NE(p.error().message.find("smirk"), std::string::npos);
}

} // namespace
} // namespace vkface::synth
