// Alignment accuracy against the true time map, per condition (see speech_conditions.hpp), on a quick set
// of sentences; tests/align/slow/ runs the paper's 30.
#include "tests/align/speech_conditions.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>

#include <algorithm>

namespace vkface::align::testing {
namespace {

constexpr std::size_t kSentences = 6;

class SpeechAlignment : public ::testing::TestWithParam<std::size_t> {};

TEST_P(SpeechAlignment, MatchesTheTrueTimeMap) {
    const Condition c = conditions()[GetParam()];
    const ConditionResult r = measure(c, kSentences);
    report(c, r);
    ASSERT_EQ(r.sentences, kSentences);
    EXPECT_LE(r.pooled.median, 0.020) << c.name;
    EXPECT_LE(r.pooled.p95, 0.050) << c.name;
}

INSTANTIATE_TEST_SUITE_P(Conditions, SpeechAlignment, ::testing::Range<std::size_t>(0, conditions().size()));

bool meetsTheCriteria(const ErrorStats& e) {
    return e.median <= 0.020 && e.p95 <= 0.050;
}

TEST(SpeechAlignment, WrongAnswersFailTheCriteria) {
    const Result<SpokenSentence> spoken = speak("The birch canoe slid on the smooth planks.", {});
    ASSERT_TRUE(spoken.ok()) << spoken.error().message;
    const SpokenSentence& reference = spoken.value();
    TempDir work;
    const double factor[] = {0.8};
    const Result<TempoChange> slower = changeTempo(reference.audio, factor, work.path());
    ASSERT_TRUE(slower.ok()) << slower.error().message;
    const TruePoints truth = phonemeTruth(reference, reference, &slower->originalToWarped);

    // Taking the subject's clock for the reference's (no alignment at all) ...
    const TimeMap identity = TimeMap::fromKnots({0, 100}, {0, 100}).value();
    EXPECT_FALSE(meetsTheCriteria(mapError(identity, truth)));
    // ... or aligning audio that says something else (the sentence backwards).
    Audio backwards = slower->audio;
    std::reverse(backwards.samples.begin(), backwards.samples.end());
    const Alignment wrong = alignAudio(reference.audio, backwards, {}).value();
    EXPECT_FALSE(meetsTheCriteria(mapError(wrong.subjectToReference, truth)));
    // The right audio passes.
    const Alignment right = alignAudio(reference.audio, slower->audio, {}).value();
    EXPECT_TRUE(meetsTheCriteria(mapError(right.subjectToReference, truth)));
}

} // namespace
} // namespace vkface::align::testing
