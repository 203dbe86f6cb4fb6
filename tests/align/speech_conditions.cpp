#include "tests/align/speech_conditions.hpp"

#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>

#include <cstdio>

namespace vkface::align::testing {

std::vector<Condition> conditions() {
    const Voice us{"en-us", 175, 50};
    return {
        {"same voice, tempo 0.8x", us, us, {0.8}},
        {"same voice, tempo 1.25x", us, us, {1.25}},
        {"same voice, non-uniform tempo", us, us, {0.8, 1.25, 1.0, 0.85, 1.2}},
        {"other voice (en-us+f3, 150 wpm, higher pitch)", us, {"en-us+f3", 150, 70}, {}},
        {"other voice + non-uniform tempo (en-us+m3)", us, {"en-us+m3", 190, 35}, {1.2, 0.85, 1.1, 0.8}},
        {"other accent (en-gb-x-rp, 160 wpm)", us, {"en-gb-x-rp", 160, 50}, {}},
    };
}

ConditionResult measure(const Condition& c, std::size_t sentences, const AlignOptions& options) {
    ConditionResult result;
    Result<std::vector<std::string>> lines = readLines("../shared/data/harvard-sentences.txt");
    if (!lines) {
        ADD_FAILURE() << lines.error().message;
        return result;
    }
    TempDir work;
    std::vector<double>& errors = result.errors;
    for (std::size_t s = 0; s < sentences && s < lines->size(); ++s) {
        const std::string& text = (*lines)[s];
        Result<SpokenSentence> reference = speak(text, c.reference);
        Result<SpokenSentence> subject = speak(text, c.subject);
        if (!reference || !subject) {
            ADD_FAILURE() << (reference ? subject.error().message : reference.error().message);
            return result;
        }
        Audio subjectAudio = subject->audio;
        TimeMap warp;
        if (!c.tempo.empty()) {
            Result<TempoChange> changed = changeTempo(subject->audio, c.tempo, work.path());
            if (!changed) {
                ADD_FAILURE() << changed.error().message;
                return result;
            }
            subjectAudio = std::move(changed->audio);
            warp = changed->originalToWarped;
        }
        const Result<Alignment> aligned = alignAudio(reference->audio, subjectAudio, options);
        if (!aligned) {
            ADD_FAILURE() << "sentence " << s << " (\"" << text << "\"): " << aligned.error().message;
            continue;
        }
        const TruePoints truth = phonemeTruth(*reference, *subject, c.tempo.empty() ? nullptr : &warp);
        // Nearly every sound is matched between the voices, so the truth covers the whole sentence.
        EXPECT_GE(truth.subject.size(), reference->phonemes.size() * 7 / 10) << "sentence " << s;
        const std::vector<double> e = absoluteErrors(aligned->subjectToReference, truth);
        result.worstSentenceP95 = std::max(result.worstSentenceP95, errorStats(e).p95);
        errors.insert(errors.end(), e.begin(), e.end());
        ++result.sentences;
    }
    result.pooled = errorStats(errors);
    return result;
}

void report(const Condition& c, const ConditionResult& r) {
    std::printf("%-48s %2zu sentences, %4zu onsets: median %5.1f ms, p95 %5.1f ms, max %6.1f ms "
                "(worst sentence p95 %5.1f ms)\n",
                c.name.c_str(), r.sentences, r.pooled.count, r.pooled.median * 1e3, r.pooled.p95 * 1e3,
                r.pooled.max * 1e3, r.worstSentenceP95 * 1e3);
    std::fflush(stdout);
}

} // namespace vkface::align::testing
