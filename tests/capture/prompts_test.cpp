#include "capture/prompts.hpp"
#include "rig/rig.hpp"
#include "tests/capture/fakes.hpp"

#include <fstream>
#include <gtest/gtest.h>

namespace vkface::capture {
namespace {

const char* kSentences = "../shared/data/harvard-sentences.txt";

TEST(Prompts, LoadsTheHarvardSentences) {
    Result<std::vector<std::string>> sentences = loadSentences(kSentences);
    ASSERT_TRUE(sentences.ok()) << sentences.error().message;
    ASSERT_EQ(sentences->size(), 720u);
    EXPECT_EQ(sentences->front(), "The birch canoe slid on the smooth planks.");
}

TEST(Prompts, PlansTheSessionAsThePaperCollectedIt) {
    Result<std::vector<std::string>> sentences = loadSentences(kSentences);
    ASSERT_TRUE(sentences.ok());
    Result<std::vector<Prompt>> plan = planPrompts(*sentences, {});
    ASSERT_TRUE(plan.ok()) << plan.error().message;
    // 30 sentences, then the 21 FACS mouth expressions twice each.
    ASSERT_EQ(plan->size(), 30u + 2 * rig::kFacsMouthCount);
    for (std::size_t i = 0; i < 30; ++i) {
        const Prompt& p = (*plan)[i];
        EXPECT_EQ(p.kind, Prompt::Kind::Sentence);
        EXPECT_EQ(p.name, (*sentences)[i]);
        ASSERT_EQ(p.steps.size(), 2u);
        EXPECT_NE(p.steps[1].instruction.find((*sentences)[i]), std::string::npos);
    }
    std::vector<std::string> expressions;
    for (std::size_t i = 30; i < plan->size(); ++i) {
        const Prompt& p = (*plan)[i];
        ASSERT_EQ(p.kind, Prompt::Kind::Expression);
        EXPECT_EQ(rig::shapes()[p.index].group, rig::Group::FacsMouth);
        EXPECT_EQ(rig::shapes()[p.index].name, p.name);
        EXPECT_EQ(p.repetition, i % 2 == 0 ? 1 : 2);
        // Neutral, onset, a hold of about a second, back to neutral.
        ASSERT_EQ(p.steps.size(), 4u);
        EXPECT_NE(p.steps[0].instruction.find("Relax"), std::string::npos);
        EXPECT_NE(p.steps[2].instruction.find("Hold"), std::string::npos);
        EXPECT_DOUBLE_EQ(p.steps[2].seconds, 1.0);
        EXPECT_NE(p.steps[3].instruction.find("neutral"), std::string::npos);
        if (p.repetition == 1) {
            expressions.push_back(p.name);
        }
    }
    ASSERT_EQ(expressions.size(), rig::kFacsMouthCount);
    EXPECT_EQ(expressions.front(), "mouthSmileLeft");
    const nlohmann::json cue = plan->back().cue(2);
    EXPECT_EQ(cue["kind"], "expression");
    EXPECT_EQ(cue["name"], "jawClench");
    EXPECT_EQ(cue["repetition"], 2);
    EXPECT_EQ(cue["step"], 2);
}

TEST(Prompts, ChoosesOtherSentencesOnRequest) {
    Result<std::vector<std::string>> sentences = loadSentences(kSentences);
    ASSERT_TRUE(sentences.ok());
    PromptPlanOptions options;
    options.firstSentence = 700;
    options.sentenceCount = 20;
    options.repetitions = 1;
    Result<std::vector<Prompt>> plan = planPrompts(*sentences, options);
    ASSERT_TRUE(plan.ok());
    EXPECT_EQ(plan->size(), 20u + rig::kFacsMouthCount);
    EXPECT_EQ((*plan)[0].index, 700u);
    options.firstSentence = 710;
    Result<std::vector<Prompt>> pastTheEnd = planPrompts(*sentences, options);
    ASSERT_FALSE(pastTheEnd.ok());
    EXPECT_NE(pastTheEnd.error().message.find("the list has 720"), std::string::npos);
}

TEST(Prompts, SaysWhatIsWrongWithTheSentenceFile) {
    Result<std::vector<std::string>> missing = loadSentences("no/such/sentences.txt");
    ASSERT_FALSE(missing.ok());
    EXPECT_NE(missing.error().message.find("--sentences"), std::string::npos);
    testing::TempDir dir;
    std::ofstream(dir / "blank.txt") << "\n\n  \n";
    Result<std::vector<std::string>> blank = loadSentences(dir / "blank.txt");
    ASSERT_FALSE(blank.ok());
    EXPECT_NE(blank.error().message.find("empty"), std::string::npos);
}

} // namespace
} // namespace vkface::capture
