// Speech that nobody recorded, with its timing known: the material the alignment tests and benchmark
// measure against. Sentences are spoken by espeak-ng through its library, so the onset of every phoneme
// comes with the audio; sox changes the tempo (WSOLA, pitch kept) segment by segment with known factors,
// so the true map between the warped and the original time is known too.
//
// The truth between two different voices (or two speaking rates) is the onsets of the phonemes both
// voices speak in the same order, as espeak-ng places them; between an utterance and a tempo change of it,
// the piecewise-linear map through the segment boundaries (sox's segment lengths as measured).
//
// espeak-ng keeps global state: calls into this file are serialized by a mutex.
#pragma once

#include "align/audio.hpp"
#include "align/labels.hpp"
#include "align/time_map.hpp"
#include "core/result.hpp"

#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace vkface::align {

struct Phoneme {
    std::string name; // espeak-ng's mnemonic ("D", "@2", "u:"); pauses start with '_'
    double onset = 0; // seconds from the start of the audio
};

struct SpokenSentence {
    Audio audio; // 22,050 Hz mono, as espeak-ng synthesizes
    std::vector<Phoneme> phonemes;
};

struct Voice {
    std::string name = "en-us"; // an espeak-ng voice, optionally with a variant: "en-us+f3", "en-gb"
    int wordsPerMinute = 175;
    int pitch = 50; // 0-100
};

Result<SpokenSentence> speak(std::string_view text, const Voice& voice);

// The lines of a text file (Harvard sentences: ../shared/data/harvard-sentences.txt), blank ones skipped.
Result<std::vector<std::string>> readLines(const std::filesystem::path& path);

struct TempoChange {
    Audio audio;
    TimeMap warpedToOriginal; // seconds in the changed audio → seconds in the original
    TimeMap originalToWarped;
};

// Splits `audio` into factors.size() equal parts and runs `sox ... tempo -s <factor>` on each (factor > 1
// is faster), in `workDir`, then joins them. One factor is a uniform change.
Result<TempoChange> changeTempo(const Audio& audio, std::span<const double> factors,
                                const std::filesystem::path& workDir);

// Matched phoneme onsets (pauses excluded): subject[k] in the subject's time, reference[k] the true time
// of the same sound in the reference. `subjectWarp` (original → warped) is applied to the subject's
// onsets when the subject audio is a tempo change of `subject`.
struct TruePoints {
    std::vector<double> subject;
    std::vector<double> reference;
};
TruePoints phonemeTruth(const SpokenSentence& reference, const SpokenSentence& subject,
                        const TimeMap* subjectWarp = nullptr);

// A stand-in for an artist's animation of a spoken sentence: per video frame, viseme and mouth shapes driven
// by the phoneme being spoken (open vowels open the jaw, p/b/m close the lips, f/v bite, s/z spread, ...),
// smoothed over ~20 ms like coarticulation; neutral where no sound is being made. Frames cover
// [0, audio duration) at `fps`. The labels of two voices of one sentence are thus each true to its own audio.
LabelTable phonemeLabels(const SpokenSentence& sentence, double fps);

struct ErrorStats {
    std::size_t count = 0;
    double median = 0; // seconds, of |estimate(subject) − reference|
    double p95 = 0;
    double max = 0;
};
ErrorStats mapError(const TimeMap& subjectToReference, const TruePoints& truth);
// Percentiles over a pooled list of absolute errors (seconds).
ErrorStats errorStats(std::vector<double> errors);
std::vector<double> absoluteErrors(const TimeMap& subjectToReference, const TruePoints& truth);

} // namespace vkface::align
