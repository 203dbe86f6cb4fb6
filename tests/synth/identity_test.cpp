// Synthetic subjects, scripts and what a protocol covers: disjoint training and held-out seeds, subjects
// that differ, conditions per session, the protocol's items, every rig shape exercised, every phoneme
// espeak-ng's English voices say known to the viseme table.
#include "synth/expressions.hpp"
#include "synth/performance.hpp"
#include "synth/speech.hpp"
#include "synth/visemes.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>
#include <tuple>

namespace vkface::synth {
namespace {

TEST(Identity, TrainingAndHeldOutSeedsAreDisjoint) {
    std::set<std::uint32_t> training, heldOut;
    for (std::uint32_t k : {0u, 1u, 2u, 99u, 1000u, 123456u, 0x7ffffffdu}) {
        const std::uint32_t t = identitySeed(Split::Training, k);
        const std::uint32_t h = identitySeed(Split::HeldOut, k);
        EXPECT_GE(t, 1u);
        EXPECT_LT(t, 0x80000000u);
        EXPECT_GE(h, 0x80000000u);
        EXPECT_EQ(splitOfSeed(t), Split::Training);
        EXPECT_EQ(splitOfSeed(h), Split::HeldOut);
        training.insert(t);
        heldOut.insert(h);
    }
    EXPECT_EQ(training.size(), 7u);
    EXPECT_EQ(heldOut.size(), 7u);
    EXPECT_STREQ(splitName(Split::HeldOut), "held-out");
}

TEST(Identity, SubjectsDifferAndRepeat) {
    using Key = std::tuple<float, float, std::string, int, int, double, float>;
    std::set<Key> seen;
    std::set<std::string> voices;
    constexpr std::uint32_t kEach = 60;
    for (Split split : {Split::Training, Split::HeldOut}) {
        for (std::uint32_t k = 0; k < kEach; ++k) {
            const Identity id = Identity::random(identitySeed(split, k));
            const Identity again = Identity::random(identitySeed(split, k));
            EXPECT_EQ(id.voice.name, again.voice.name);
            EXPECT_EQ(id.appearance.skinTone, again.appearance.skinTone);
            EXPECT_EQ(id.expressiveness, again.expressiveness);
            ASSERT_TRUE(validateVoice(id.voice)) << id.voice.name;
            EXPECT_GE(id.voice.wordsPerMinute, 140);
            EXPECT_LE(id.voice.wordsPerMinute, 200);
            EXPECT_GE(id.expressiveness, 0.6f);
            EXPECT_LE(id.expressiveness, 1.3f);
            EXPECT_GE(id.blinksPerMinute, 10.0f);
            EXPECT_LE(id.blinksPerMinute, 25.0f);
            EXPECT_TRUE(renderer::validate(id.appearance));
            seen.insert({id.appearance.skinTone, id.appearance.faceWidth, id.voice.name, id.voice.wordsPerMinute,
                         id.voice.pitch, id.tempo, id.expressiveness});
            voices.insert(id.voice.name.substr(0, id.voice.name.find('+')));
        }
    }
    EXPECT_EQ(seen.size(), 2 * kEach) << "two subjects came out alike";
    EXPECT_GE(voices.size(), 4u) << "accents vary";
}

TEST(Identity, SessionsDifferAndDriftSlowly) {
    const Identity id = Identity::random(identitySeed(Split::Training, 5));
    const SessionConditions a = id.conditions(0), again = id.conditions(0), b = id.conditions(1);
    EXPECT_EQ(a.slippage.rotation, again.slippage.rotation);
    EXPECT_EQ(a.lighting.room, again.lighting.room);
    EXPECT_NE(a.slippage.rotation, b.slippage.rotation);
    EXPECT_LT(glm::length(a.slippageDrift.translation),
              glm::length(glm::vec3(0.003f)) * 0.3f * id.slippageScale + 1e-6f);
    std::size_t dark = 0;
    for (std::uint32_t s = 0; s < 200; ++s) {
        const SessionConditions c = id.conditions(s);
        EXPECT_GE(c.lighting.room, 0.0f);
        EXPECT_LE(c.lighting.room, 1.0f);
        EXPECT_GT(c.lighting.leds, 0.5f);
        EXPECT_GT(c.exposure, 0.7f);
        EXPECT_LT(c.exposure, 1.4f);
        dark += c.lighting.room < 0.1f ? 1 : 0;
    }
    EXPECT_GT(dark, 20u) << "some sessions in a dark room, LEDs only";
    EXPECT_LT(dark, 100u);
}

TEST(Script, ProtocolHasEverySentenceAndEachExpressionRepeated) {
    const std::vector<std::string> sentences = {"One sentence.", "Another sentence.", "A third one here."};
    const Script a = Script::protocol(sentences, 4, 2);
    const Script b = Script::protocol(sentences, 5, 2);
    std::map<std::string, int> counts;
    int said = 0, overlays = 0;
    for (const ScriptItem& item : a.items) {
        if (item.kind == SegmentKind::Sentence) {
            ++said;
            overlays += item.overlay.empty() ? 0 : 1;
            if (!item.overlay.empty()) {
                ASSERT_NE(findExpression(item.overlay), nullptr);
                EXPECT_TRUE(findExpression(item.overlay)->withSpeech);
            }
        } else if (item.kind != SegmentKind::Neutral) {
            ++counts[item.text];
            if (!item.overlay.empty()) {
                ASSERT_NE(findExpression(item.overlay), nullptr);
                EXPECT_EQ(findExpression(item.overlay)->region, ExpressionRegion::Eye);
                ++counts[item.overlay];
            }
        }
    }
    EXPECT_EQ(said, 3);
    EXPECT_EQ(counts.size(), expressionNames().size());
    for (const auto& [name, n] : counts) {
        EXPECT_EQ(n, 2) << name;
    }
    const auto order = [](const Script& s) {
        std::vector<std::string> v;
        for (const ScriptItem& i : s.items) {
            v.push_back(i.text);
        }
        return v;
    };
    EXPECT_EQ(order(a), order(Script::protocol(sentences, 4, 2)));
    EXPECT_NE(order(a), order(b));
}

TEST(Visemes, EveryPhonemeOfTheEnglishVoicesIsKnown) {
    const std::vector<std::string> sentences = {
        "The birch canoe slid on the smooth planks.", "Glue the sheet to the dark blue background.",
        "A pot of tea helps to pass the evening.",    "The beauty of the view stunned the young boy.",
        "Her purse was full of useless trash.",       "The boy was there when the sun rose.",
        "Four hours of steady work faced us.",        "Oak is strong and also gives shade.",
        "The young girl gave no clear response.",     "The fish twisted and turned on the bent hook."};
    std::set<std::string> heard;
    for (const char* voice :
         {"en-us", "en", "en-gb-x-rp", "en-gb-scotland", "en-us-nyc", "en-029", "en-gb-x-gbclan", "en-gb-x-gbcwmd"}) {
        std::string text;
        for (const std::string& s : sentences) {
            text += s + " ";
        }
        Result<align::SpokenSentence> spoken = speakFresh(text, {voice, 175, 50});
        ASSERT_TRUE(spoken) << voice << ": " << spoken.error().message;
        for (const align::Phoneme& p : spoken->phonemes) {
            heard.insert(p.name);
            EXPECT_TRUE(phonemeGesture(p.name).known) << voice << " says '" << p.name << "'";
        }
    }
    EXPECT_GT(heard.size(), 45u);
    // Stand-ins for names outside the table, by their first character.
    EXPECT_FALSE(phonemeGesture("Q9").known);
    EXPECT_TRUE(phonemeGesture("_:").pause);
    EXPECT_EQ(phonemeGesture("aI").parts.size(), 2u);
    EXPECT_EQ(primaryShape("p"), static_cast<int>(*rig::indexOf("mouthClose")));
    EXPECT_EQ(primaryShape("f"), static_cast<int>(*rig::indexOf("visemeFF")));
}

// Over a few subjects' protocols, every shape of the rig goes past half in at least 1% of the samples.
TEST(Coverage, EveryShapeIsExercisedByTheProtocol) {
    const std::vector<std::string> sentences = {
        "The birch canoe slid on the smooth planks.", "Glue the sheet to the dark blue background.",
        "The juice of lemons makes fine punch.",      "Rice is often served in round bowls.",
        "Four hours of steady work faced us.",        "The fish twisted and turned on the bent hook."};
    std::array<std::size_t, rig::kShapeCount> above{};
    std::size_t samples = 0;
    for (std::uint32_t k = 0; k < 3; ++k) {
        const Identity id = Identity::random(identitySeed(Split::Training, 20 + k));
        Result<Performance> p = perform(id, Script::protocol(sentences, 100 + k, 2));
        ASSERT_TRUE(p) << p.error().message;
        for (const Weights& w : p->weights) {
            for (std::size_t s = 0; s < rig::kShapeCount; ++s) {
                above[s] += w[s] > 0.5f ? 1 : 0;
            }
        }
        samples += p->sampleCount();
    }
    for (std::size_t s = 0; s < rig::kShapeCount; ++s) {
        EXPECT_GE(static_cast<double>(above[s]) / static_cast<double>(samples), 0.01)
            << rig::shapes()[s].name << ": " << above[s] << " of " << samples << " samples past 0.5";
    }
}

} // namespace
} // namespace vkface::synth
