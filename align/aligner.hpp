// Audio-to-audio alignment of two utterances of the same sentence (the paper's Section 4, "Label Transfer
// via Audio Alignment"): both are brought to one analysis rate, turned into STFT magnitudes, trimmed of
// leading and trailing silence, and aligned by DTW on the cosine distance between their frames.
//
// Rates: the analysis rate is the reference's unless set; an input at another rate is resampled to it
// (libsamplerate), never rejected.
//
// Silence: frames at either end quieter than the utterance's loudest frame by more than `silenceDb` are
// trimmed (keeping `silenceMarginSeconds` of them), and only the speech between is aligned, from its first
// frame to its last (energy trim, not open-ended DTW). Outside speech the map runs at unit rate from the
// speech boundaries, clamped to the reference's extent: a subject's pause before speaking maps to the
// reference's own pause before speaking.
//
// Features: each magnitude is divided by the utterance's largest and log-compressed, x → log(1 + c·x)
// (c = `compression`; 0 keeps plain magnitudes), which weighs quiet consonants nearer to loud vowels and
// makes the distance insensitive to recording level; then each bin's mean over the speech is subtracted,
// which removes the long-term colouring of a voice and a microphone, before the frames are normalized for
// the cosine distance. On espeak-ng voices of different pitch and timbre this and the symmetric1 step
// weights (DtwOptions) bring the 95th percentile of the timing error from ~130 ms to ~15 ms.
//
// Thread safety: alignAudio may run concurrently on different inputs.
#pragma once

#include "align/audio.hpp"
#include "align/dtw.hpp"
#include "align/spectrogram.hpp"
#include "align/time_map.hpp"
#include "core/result.hpp"

#include <cstddef>
#include <utility>
#include <vector>

namespace vkface::align {

struct AlignOptions {
    double analysisRate = 0; // Hz; 0: the reference's rate. An input at another rate is resampled (libsamplerate)
    StftOptions stft;
    double compression = 100;
    bool subtractMean = true; // per-bin mean over the speech removed (speaker and channel colouring)
    double silenceDb = 45;
    double silenceMarginSeconds = 0.03;
    double minPeakDbfs = -60; // audio whose loudest frame is quieter than this is rejected as silent
    double maxWarp = 3.0;     // speech of one may last at most this many times the other's
    double bandSeconds = 0;   // > 0: Sakoe-Chiba band of this half-width (dtw.bandRadius is set from it)
    DtwOptions dtw;
    std::size_t previewSize = 0; // > 0: keep a sampled cost matrix of at most this many pixels a side
};

struct SpeechSpan {
    std::size_t firstFrame = 0; // STFT frames [firstFrame, firstFrame + frames)
    std::size_t frames = 0;
    double begin = 0; // seconds: centre times of the first and last frame
    double end = 0;
};

// The local cost d(i, j) sampled on a grid over the aligned speech frames (rows: reference).
struct CostPreview {
    std::size_t rows = 0;
    std::size_t columns = 0;
    std::vector<float> cost;
};

struct StageSeconds {
    double resample = 0;
    double stft = 0;
    double dtw = 0;
};

struct Alignment {
    TimeMap subjectToReference; // defined on [0, subject duration], values in [0, reference duration]
    double referenceDuration = 0;
    double subjectDuration = 0;
    double hopSeconds = 0;
    SpeechSpan referenceSpeech;
    SpeechSpan subjectSpeech;
    DtwResult dtw; // path in speech frames: row r is STFT frame referenceSpeech.firstFrame + r
    CostPreview preview;
    StageSeconds seconds;
    std::size_t featureDims = 0;
    std::size_t peakBytes = 0; // resampled audio, spectrograms, features and the DTW search, all held at once
};

// Errors say which input is at fault: no samples, shorter than one STFT window, silent, or speech lengths
// further apart than `maxWarp`.
Result<Alignment> alignAudio(const Audio& reference, const Audio& subject, const AlignOptions& options);

// The same, keeping its feature and search buffers from one pair to the next: a batch of pairs then
// allocates (and faults in) its working memory once. Not for concurrent use; one per thread.
class Aligner {
public:
    explicit Aligner(AlignOptions options = {})
        : options_(std::move(options)) {}

    Result<Alignment> align(const Audio& reference, const Audio& subject);
    const AlignOptions& options() const { return options_; }

private:
    AlignOptions options_;
    FeatureMatrix referenceFeatures_;
    FeatureMatrix subjectFeatures_;
    DtwWorkspace dtw_;
};

} // namespace vkface::align
