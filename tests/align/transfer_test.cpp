// Label transfer end to end: files in, files out, on speech whose true labels are known for both voices
// (align/speech_corpus.hpp: phonemeLabels), so the transferred labels can be compared with the subject's own.
#include "align/label_transfer.hpp"
#include "align/speech_corpus.hpp"
#include "core/files.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <fmt/format.h>
#include <fstream>

namespace vkface::align {
namespace {

constexpr const char* kSentence = "A large size in stockings is hard to sell.";

double meanAbsoluteDifference(const LabelTable& a, const LabelTable& b) {
    EXPECT_EQ(a.shapes, b.shapes);
    const std::size_t rows = std::min(a.rows(), b.rows());
    double sum = 0;
    for (std::size_t r = 0; r < rows; ++r) {
        for (std::size_t c = 0; c < a.shapes.size(); ++c) {
            sum += std::abs(a.weight(r, c) - b.weight(r, c));
        }
    }
    return sum / static_cast<double>(rows * a.shapes.size());
}

// The reference's labels stretched linearly to the subject's length: what transfer without alignment gives.
LabelTable stretched(const LabelTable& reference, double referenceSeconds, double subjectSeconds, double fps) {
    Alignment linear;
    linear.referenceDuration = referenceSeconds;
    linear.subjectDuration = subjectSeconds;
    linear.subjectToReference = TimeMap::fromKnots({0, subjectSeconds}, {0, referenceSeconds}).value();
    TransferOptions options;
    options.fps = fps;
    return transferLabels(reference, linear, options).value();
}

struct Recording {
    SpokenSentence speech;
    LabelTable truth;
};

Recording record(const testing::TempDir& dir, const std::string& name, const Voice& voice, double fps,
                 std::vector<double> tempo = {}) {
    Recording r{speak(kSentence, voice).value(), {}};
    if (!tempo.empty()) {
        const TempoChange change = changeTempo(r.speech.audio, tempo, dir.path()).value();
        r.speech.audio = change.audio;
        for (Phoneme& p : r.speech.phonemes) {
            p.onset = change.originalToWarped(p.onset);
        }
    }
    r.truth = phonemeLabels(r.speech, fps);
    EXPECT_TRUE(writeWav(dir / (name + ".wav"), r.speech.audio.samples, wavFormat(r.speech.audio)).ok());
    return r;
}

TEST(LabelTransfer, TransferredLabelsMatchTheSubjectsOwn) {
    testing::TempDir dir;
    const Recording reference = record(dir, "reference", {}, 30);
    ASSERT_TRUE(writeLabels(dir / "reference.csv", reference.truth).ok());
    const Recording subject = record(dir, "subject", {"en-us+f3", 150, 65}, 60, {1.2, 0.85, 1.1});

    TransferJob job{"",
                    "",
                    dir / "reference.wav",
                    dir / "reference.csv",
                    dir / "subject.wav",
                    dir / "out" / "subject.csv",
                    dir / "out" / "subject.png"};
    TransferSettings settings;
    settings.transfer.fps = 60;
    const Result<TransferReport> report = runTransfer(job, settings);
    ASSERT_TRUE(report.ok()) << report.error().message;
    EXPECT_EQ(report->frames, subject.truth.rows());

    const Result<LabelTable> transferred = readLabels(job.outLabels);
    ASSERT_TRUE(transferred.ok()) << transferred.error().message;
    ASSERT_EQ(transferred->rows(), subject.truth.rows());
    const double aligned = meanAbsoluteDifference(transferred.value(), subject.truth);
    const double naive = meanAbsoluteDifference(
        stretched(reference.truth, reference.speech.audio.duration(), subject.speech.audio.duration(), 60),
        subject.truth);
    std::printf("mean |weight error|: aligned %.4f, linear stretch %.4f\n", aligned, naive);
    EXPECT_LT(aligned, 0.5 * naive);
    EXPECT_LT(aligned, 0.03);

    std::size_t neutralAgree = 0;
    for (std::size_t r = 0; r < subject.truth.rows(); ++r) {
        neutralAgree += transferred->neutral[r] == subject.truth.neutral[r];
    }
    EXPECT_GE(neutralAgree, subject.truth.rows() * 95 / 100);

    const cv::Mat plot = cv::imread(job.plot.string());
    ASSERT_FALSE(plot.empty()) << "no readable PNG at " << job.plot;
    EXPECT_GT(plot.rows, 500);
    EXPECT_FALSE(std::filesystem::exists(temporaryFileFor(job.outLabels)));
    EXPECT_FALSE(std::filesystem::exists(temporaryFileFor(job.plot)));
}

TEST(LabelTransfer, ALabelFileOfTheWrongLengthWritesNothing) {
    testing::TempDir dir;
    const Recording reference = record(dir, "reference", {}, 30);
    record(dir, "subject", {"en-us+m2", 160, 50}, 30);
    LabelTable cut = reference.truth; // the first half of the frames only
    const std::size_t keep = cut.rows() / 2;
    cut.frames.resize(keep);
    cut.times.resize(keep);
    cut.neutral.resize(keep);
    cut.weights.resize(keep * cut.shapes.size());
    ASSERT_TRUE(writeLabels(dir / "reference.csv", cut).ok());

    TransferJob job{"", "", dir / "reference.wav", dir / "reference.csv", dir / "subject.wav", dir / "subject.csv", {}};
    const Result<TransferReport> report = runTransfer(job, {});
    ASSERT_FALSE(report.ok());
    EXPECT_NE(report.error().message.find("reference.csv"), std::string::npos) << report.error().message;
    EXPECT_NE(report.error().message.find(fmt::format("have {} frames", keep)), std::string::npos)
        << report.error().message;
    EXPECT_FALSE(std::filesystem::exists(job.outLabels));
}

TEST(LabelTransfer, RefusesToOverwriteTheReferenceLabels) {
    testing::TempDir dir;
    const Recording reference = record(dir, "reference", {}, 30);
    ASSERT_TRUE(writeLabels(dir / "reference.csv", reference.truth).ok());
    const std::string before = formatLabels(reference.truth);
    TransferJob job{
        "", "", dir / "reference.wav", dir / "reference.csv", dir / "reference.wav", dir / "." / "reference.csv", {}};
    const Result<TransferReport> report = runTransfer(job, {});
    ASSERT_FALSE(report.ok());
    EXPECT_NE(report.error().message.find("is the reference labels file"), std::string::npos);
    EXPECT_EQ(formatLabels(readLabels(dir / "reference.csv").value()), before);
}

TEST(Batch, PlansSubjectsTimesSentencesAndRunsThem) {
    testing::TempDir dir;
    const std::filesystem::path ref = dir / "reference", subjects = dir / "subjects", out = dir / "labels";
    std::filesystem::create_directories(ref);
    std::filesystem::create_directories(subjects / "anna");
    std::filesystem::create_directories(subjects / "ben");
    const char* texts[] = {"Glue the sheet to the dark blue background.", "Rice is often served in round bowls."};
    const Voice voices[] = {{"en-us+f4", 160, 60}, {"en-us+m1", 190, 45}};
    for (int s = 0; s < 2; ++s) {
        const std::string name = fmt::format("h01_{:02}", s + 1);
        const SpokenSentence spoken = speak(texts[s], {}).value();
        ASSERT_TRUE(writeWav(ref / (name + ".wav"), spoken.audio.samples, wavFormat(spoken.audio)).ok());
        ASSERT_TRUE(writeLabels(ref / (name + ".csv"), phonemeLabels(spoken, 30)).ok());
        for (int v = 0; v < 2; ++v) {
            const SpokenSentence other = speak(texts[s], voices[v]).value();
            ASSERT_TRUE(writeWav(subjects / (v == 0 ? "anna" : "ben") / (name + ".wav"), other.audio.samples,
                                 wavFormat(other.audio))
                            .ok());
        }
    }
    const Audio unmatched = speak("Unmatched.", {}).value().audio;
    ASSERT_TRUE(writeWav(subjects / "ben" / "h09_09.wav", unmatched.samples, wavFormat(unmatched)).ok());
    std::ofstream(subjects / "ben" / "notes.txt") << "not audio";

    const Result<BatchPlan> plan = planBatch(ref, subjects, out, true);
    ASSERT_TRUE(plan.ok()) << plan.error().message;
    ASSERT_EQ(plan->jobs.size(), 4u);
    ASSERT_EQ(plan->skipped.size(), 1u);
    EXPECT_NE(plan->skipped[0].find("ben/h09_09.wav: no reference"), std::string::npos) << plan->skipped[0];
    EXPECT_EQ(plan->jobs[0].subject, "anna");
    EXPECT_EQ(plan->jobs[0].outLabels, out / "anna" / "h01_01.csv");

    TransferSettings settings;
    for (const TransferJob& job : plan->jobs) {
        const Result<TransferReport> report = runTransfer(job, settings);
        ASSERT_TRUE(report.ok()) << job.subject << "/" << job.sentence << ": " << report.error().message;
        EXPECT_TRUE(readLabels(job.outLabels).ok());
        EXPECT_TRUE(std::filesystem::exists(job.plot));
    }
}

TEST(Batch, MissingOrEmptyFoldersAreErrors) {
    testing::TempDir dir;
    Result<BatchPlan> plan = planBatch(dir / "nope", dir.path(), dir / "out", false);
    ASSERT_FALSE(plan.ok());
    EXPECT_NE(plan.error().message.find("is not a folder"), std::string::npos);
    std::filesystem::create_directories(dir / "ref");
    std::filesystem::create_directories(dir / "subjects");
    plan = planBatch(dir / "ref", dir / "subjects", dir / "out", false);
    ASSERT_FALSE(plan.ok());
    EXPECT_NE(plan.error().message.find("holds no reference sentence"), std::string::npos);
}

} // namespace
} // namespace vkface::align
