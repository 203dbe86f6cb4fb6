// The accuracy study on 30 sentences per condition (Harvard lists 1-3: as many as the paper's subjects
// spoke), with the figures pooled over each condition's set. Labelled `slow` (about a minute); the quick set is in
// speech_alignment_test.cpp.
#include "tests/align/speech_conditions.hpp"

#include <gtest/gtest.h>

#include <algorithm>

namespace vkface::align::testing {
namespace {

constexpr std::size_t kSentences = 30;

TEST(SpeechAlignmentFullSet, EveryConditionMatchesTheTrueTimeMap) {
    ConditionResult all;
    for (const Condition& c : conditions()) {
        const ConditionResult r = measure(c, kSentences);
        report(c, r);
        EXPECT_EQ(r.sentences, kSentences);
        EXPECT_LE(r.pooled.median, 0.020) << c.name;
        EXPECT_LE(r.pooled.p95, 0.050) << c.name;
        all.errors.insert(all.errors.end(), r.errors.begin(), r.errors.end());
        all.sentences += r.sentences;
        all.worstSentenceP95 = std::max(all.worstSentenceP95, r.worstSentenceP95);
    }
    all.pooled = errorStats(all.errors);
    report({"all conditions", {}, {}, {}}, all);
    EXPECT_LE(all.pooled.median, 0.020);
    EXPECT_LE(all.pooled.p95, 0.050);
}

} // namespace
} // namespace vkface::align::testing
