// The aligner on whole utterances: silence at the ends, other sample rates, and the inputs it must refuse.
#include "align/aligner.hpp"
#include "align/speech_corpus.hpp"

#include <gtest/gtest.h>

#include <random>

namespace vkface::align {
namespace {

constexpr const char* kSentence = "The birch canoe slid on the smooth planks.";
constexpr const char* kOtherSentences = "Glue the sheet to the dark blue background. It's easy to tell the depth of a "
                                        "well. These days a chicken leg is a rare dish. Rice is often served in round "
                                        "bowls. The juice of lemons makes fine punch.";

Audio padded(const Audio& a, double before, double after) {
    Audio out;
    out.sampleRate = a.sampleRate;
    out.samples.assign(static_cast<std::size_t>(before * a.sampleRate), 0.0f);
    out.samples.insert(out.samples.end(), a.samples.begin(), a.samples.end());
    out.samples.resize(out.samples.size() + static_cast<std::size_t>(after * a.sampleRate), 0.0f);
    return out;
}

std::string alignError(const Audio& reference, const Audio& subject, const AlignOptions& options = {}) {
    const Result<Alignment> r = alignAudio(reference, subject, options);
    return r.ok() ? std::string("(aligned)") : r.error().message;
}

TEST(Aligner, SilenceAtTheEndsIsTrimmedAndMappedAtUnitRate) {
    const SpokenSentence reference = speak(kSentence, {}).value();
    SpokenSentence subject = speak(kSentence, {"en-us+m3", 150, 45}).value();
    subject.audio = padded(subject.audio, 0.8, 0.5);
    for (Phoneme& p : subject.phonemes) {
        p.onset += 0.8;
    }
    const Alignment a = alignAudio(reference.audio, subject.audio, {}).value();
    EXPECT_NEAR(a.subjectSpeech.begin, 0.8, 0.05);
    EXPECT_NEAR(a.subjectDuration - a.subjectSpeech.end, 0.5, 0.08);

    const ErrorStats e = mapError(a.subjectToReference, phonemeTruth(reference, subject));
    EXPECT_LE(e.median, 0.020);
    EXPECT_LE(e.p95, 0.050);
    // The pause before speaking maps to the reference's own (shorter) pause, never before its start.
    EXPECT_DOUBLE_EQ(a.subjectToReference(0.0), 0.0);
    EXPECT_NEAR(a.subjectToReference(0.7), std::max(0.0, a.referenceSpeech.begin - 0.1), 0.02);
    EXPECT_DOUBLE_EQ(a.subjectToReference(a.subjectDuration), a.referenceDuration);
}

TEST(Aligner, ASubjectAtAnotherSampleRateIsResampled) {
    const SpokenSentence reference = speak(kSentence, {}).value();
    SpokenSentence subject = speak(kSentence, {"en-us+f2", 160, 60}).value();
    subject.audio = resample(subject.audio, 16000).value();
    const Alignment a = alignAudio(reference.audio, subject.audio, {}).value();
    EXPECT_NEAR(a.subjectDuration, subject.audio.duration(), 1e-9);
    const ErrorStats e = mapError(a.subjectToReference, phonemeTruth(reference, subject));
    EXPECT_LE(e.median, 0.020);
    EXPECT_LE(e.p95, 0.050);
}

TEST(Aligner, OneAlignerForManyPairsGivesWhatFreshOnesGive) {
    const SpokenSentence reference = speak(kSentence, {}).value();
    const SpokenSentence longer = speak(kOtherSentences, {}).value();
    const SpokenSentence subject = speak(kSentence, {"en-us+m3", 150, 45}).value();
    Aligner aligner;
    for (const auto& [ref, sub] : {std::pair{&longer, &longer}, {&reference, &subject}, {&subject, &reference}}) {
        const Alignment reused = aligner.align(ref->audio, sub->audio).value();
        const Alignment fresh = alignAudio(ref->audio, sub->audio, {}).value();
        EXPECT_EQ(reused.dtw.cost, fresh.dtw.cost);
        EXPECT_EQ(reused.dtw.path.size(), fresh.dtw.path.size());
        for (double t = 0; t < sub->audio.duration(); t += 0.1) {
            ASSERT_EQ(reused.subjectToReference(t), fresh.subjectToReference(t)) << t;
        }
    }
}

TEST(Aligner, EmptyAudioIsRefused) {
    const Audio speech = speak(kSentence, {}).value().audio;
    const Audio empty{{}, 22050};
    EXPECT_NE(alignError(speech, empty).find("subject audio has no samples"), std::string::npos);
    EXPECT_NE(alignError(empty, speech).find("reference audio has no samples"), std::string::npos);
    const Audio blip{std::vector<float>(100, 0.5f), 22050};
    EXPECT_NE(alignError(speech, blip).find("shorter than one 25 ms STFT window"), std::string::npos);
}

TEST(Aligner, SilentAudioIsRefused) {
    const Audio speech = speak(kSentence, {}).value().audio;
    const Audio zeros{std::vector<float>(22050 * 2, 0.0f), 22050};
    const std::string message = alignError(speech, zeros);
    EXPECT_NE(message.find("subject audio is silent"), std::string::npos) << message;

    Audio hiss{std::vector<float>(22050 * 2), 22050}; // noise at about -80 dBFS: a muted microphone
    std::mt19937 rng(3);
    std::normal_distribution<float> noise(0.0f, 1e-4f);
    for (float& s : hiss.samples) {
        s = noise(rng);
    }
    EXPECT_NE(alignError(hiss, speech).find("reference audio is silent"), std::string::npos);
}

TEST(Aligner, NonFiniteSamplesAreRefused) {
    Audio speech = speak(kSentence, {}).value().audio;
    Audio broken = speech;
    broken.samples[1000] = std::numeric_limits<float>::quiet_NaN();
    EXPECT_NE(alignError(speech, broken).find("non-finite"), std::string::npos);
}

TEST(Aligner, SpeechLengthsBeyondAnyPlausibleWarpAreRefused) {
    const Audio one = speak(kSentence, {}).value().audio;
    const Audio five = speak(kOtherSentences, {}).value().audio;
    const std::string message = alignError(one, five);
    EXPECT_NE(message.find("more than 3.0× apart"), std::string::npos) << message;
    EXPECT_NE(message.find("same sentence"), std::string::npos) << message;
    AlignOptions lenient;
    lenient.maxWarp = 20;
    EXPECT_EQ(alignError(one, five, lenient), "(aligned)");
}

TEST(Aligner, BandAndPreviewOptions) {
    const SpokenSentence reference = speak(kSentence, {}).value();
    const SpokenSentence subject = speak(kSentence, {"en-us", 150, 50}).value();
    AlignOptions options;
    options.bandSeconds = 0.3;
    options.previewSize = 64;
    const Alignment a = alignAudio(reference.audio, subject.audio, options).value();
    EXPECT_EQ(a.dtw.method, SearchMethod::Band);
    EXPECT_LT(a.dtw.cells, a.referenceSpeech.frames * a.subjectSpeech.frames);
    EXPECT_EQ(a.preview.rows, 64u);
    EXPECT_EQ(a.preview.columns, 64u);
    const ErrorStats e = mapError(a.subjectToReference, phonemeTruth(reference, subject));
    EXPECT_LE(e.p95, 0.050);
}

TEST(Aligner, PairsBeyondTheCellBudgetUseTheMultiscaleSearch) {
    const SpokenSentence reference = speak(kOtherSentences, {}).value();
    const SpokenSentence subject = speak(kOtherSentences, {"en-us+f3", 190, 60}).value();
    AlignOptions options;
    options.dtw.maxCells = 100'000; // a tenth of this ~10 s pair's matrix
    const Alignment fast = alignAudio(reference.audio, subject.audio, options).value();
    const Alignment full = alignAudio(reference.audio, subject.audio, {}).value();
    EXPECT_EQ(fast.dtw.method, SearchMethod::Multiscale);
    EXPECT_EQ(full.dtw.method, SearchMethod::Full);
    EXPECT_LT(fast.dtw.cells, full.dtw.cells / 4);
    const TruePoints truth = phonemeTruth(reference, subject);
    const ErrorStats e = mapError(fast.subjectToReference, truth);
    EXPECT_LE(e.median, 0.020);
    EXPECT_LE(e.p95, 0.050);
    EXPECT_NEAR(fast.dtw.cost, full.dtw.cost, 0.01 * full.dtw.cost);
}

} // namespace
} // namespace vkface::align
