// The alignment accuracy study on synthetic speech, shared by the quick test (a few sentences per
// condition) and the slow one (the paper's 30 sentences).
//
// What "true" means here (align/speech_corpus.hpp): espeak-ng reports where it puts every phoneme, so
// the truth between any two renditions of a sentence is the onsets of the phonemes both make, in order;
// a sox tempo change moves the subject's onsets through the known segment map. The error is, at each
// matched phoneme onset of the subject, |aligned reference time − true reference time|. Between two
// voices this is the synthesizer's own timing; no human labelling is involved, so it measures the
// aligner against a definite answer rather than against itself.
#pragma once

#include "align/aligner.hpp"
#include "align/speech_corpus.hpp"
#include "tests/support/temp_dir.hpp"

#include <string>
#include <vector>

namespace vkface::align::testing {

using ::vkface::testing::TempDir;

struct Condition {
    std::string name;
    Voice reference;
    Voice subject;
    std::vector<double> tempo; // sox tempo factors, segment by segment; empty: none
};

std::vector<Condition> conditions();

struct ConditionResult {
    std::vector<double> errors; // seconds, one per matched onset
    ErrorStats pooled;
    double worstSentenceP95 = 0;
    std::size_t sentences = 0;
};

// Aligns `sentences` Harvard sentences (from ../shared/data) under `c`; fails the current test on any
// error of the pipeline itself.
ConditionResult measure(const Condition& c, std::size_t sentences, const AlignOptions& options = {});

// "same voice, tempo 0.8x: 8 sentences, 201 onsets, median 6.3 ms, p95 13.0 ms, max 16.5 ms"
void report(const Condition& c, const ConditionResult& r);

} // namespace vkface::align::testing
