// Label transfer on synthetic subjects, as `vkface synth-transfer` measures it: exact on the reference
// itself, and within the target for a held-out subject in another voice.
#include "synth/transfer_study.hpp"

#include <gtest/gtest.h>

#include <algorithm>

namespace vkface::synth {
namespace {

const std::string kSentence = "The birch canoe slid on the smooth planks.";

TEST(TransferStudy, TrueLabelsAreThePerformanceAtTheVideoFrames) {
    const Identity id = Identity::random(identitySeed(Split::Training, 0));
    Result<ReferenceTake> take = referenceTake(id, kSentence, 30);
    ASSERT_TRUE(take) << take.error().message;
    const align::LabelTable& labels = take->labels;
    ASSERT_EQ(labels.shapes.size(), rig::kShapeCount);
    EXPECT_NEAR(static_cast<double>(labels.rows()), take->performance.audio.duration() * 30, 1.0);
    for (std::size_t r = 0; r < labels.rows(); r += 7) {
        EXPECT_DOUBLE_EQ(labels.times[r], static_cast<double>(r) / 30);
        const Weights w = take->performance.weightsAt(labels.times[r]);
        for (std::size_t c = 0; c < rig::kShapeCount; ++c) {
            ASSERT_EQ(labels.weight(r, c), w[c]);
        }
        EXPECT_EQ(labels.neutral[r], take->performance.neutralAt(labels.times[r]));
    }
    // The label format takes them as they are.
    Result<align::LabelTable> parsed = align::parseLabels(align::formatLabels(labels), "take.csv");
    ASSERT_TRUE(parsed) << parsed.error().message;
    EXPECT_EQ(parsed->rows(), labels.rows());
}

TEST(TransferStudy, TheReferenceCarriedToItselfIsExact) {
    const Identity id = Identity::random(identitySeed(Split::Training, 0));
    Result<ReferenceTake> take = referenceTake(id, kSentence, 30);
    ASSERT_TRUE(take);
    align::Aligner aligner;
    TransferErrors errors;
    ASSERT_TRUE(measureTransfer(take.value(), id, kSentence, aligner, 30, errors));
    ASSERT_GT(errors.aligned.size(), 40u);
    EXPECT_LT(*std::max_element(errors.aligned.begin(), errors.aligned.end()), 1e-3);
    EXPECT_GT(align::errorStats(errors.rest).median, 0.01); // there was something to carry
}

TEST(TransferStudy, AHeldOutSubjectIsLabelledWithinTheTarget) {
    const Identity reference = Identity::random(identitySeed(Split::Training, 0));
    const Identity subject = Identity::random(identitySeed(Split::HeldOut, 1));
    ASSERT_NE(reference.voice.name, subject.voice.name);
    align::Aligner aligner;
    TransferErrors errors;
    for (const std::string& sentence : {kSentence, std::string("Glue the sheet to the dark blue background.")}) {
        Result<ReferenceTake> take = referenceTake(reference, sentence, 30);
        ASSERT_TRUE(take);
        Result<void> done = measureTransfer(take.value(), subject, sentence, aligner, 30, errors);
        ASSERT_TRUE(done) << done.error().message;
    }
    const double median = align::errorStats(errors.aligned).median;
    EXPECT_LE(median, 0.03);
    EXPECT_LT(align::errorStats(errors.timing).p95, 0.03); // seconds
    EXPECT_LT(2 * median, align::errorStats(errors.rest).median) << "better than no labels at all";
}

} // namespace
} // namespace vkface::synth
