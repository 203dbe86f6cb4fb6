#include "align/aligner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <optional>

namespace vkface::align {

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point start) {
    return std::chrono::duration<double>(Clock::now() - start).count();
}

Result<void> checkSamples(const Audio& audio, const char* what) {
    if (audio.samples.empty() || !(audio.sampleRate > 0)) {
        return makeError(fmt::format("{} audio has no samples: record or export it again", what));
    }
    for (float s : audio.samples) {
        if (!std::isfinite(s)) {
            return makeError(fmt::format("{} audio holds non-finite samples (NaN or infinity)", what));
        }
    }
    return {};
}

// The audio at the analysis rate: `audio` itself, or a resampled copy kept in `storage`.
Result<const Audio*> atRate(const Audio& audio, double rate, std::optional<Audio>& storage) {
    if (audio.sampleRate == rate) {
        return &audio;
    }
    VKFACE_ASSIGN(storage, resample(audio, rate));
    return &*storage;
}

Result<SpeechSpan> findSpeech(const FrameGrid& grid, const std::vector<float>& energyDb, const AlignOptions& options,
                              const char* what) {
    if (grid.frames == 0) {
        return makeError(
            fmt::format("{} audio is shorter than one {} ms STFT window", what, options.stft.windowSeconds * 1000));
    }
    const float peak = *std::max_element(energyDb.begin(), energyDb.end());
    if (peak < options.minPeakDbfs) {
        return makeError(fmt::format("{} audio is silent: its loudest frame is at {:.1f} dBFS, below the {:.0f} dBFS "
                                     "expected of speech (check the microphone, or lower --min-peak-db)",
                                     what, peak, options.minPeakDbfs));
    }
    const auto threshold = static_cast<float>(peak - options.silenceDb);
    std::size_t first = 0;
    while (energyDb[first] < threshold) {
        ++first;
    }
    std::size_t last = grid.frames - 1;
    while (energyDb[last] < threshold) {
        --last;
    }
    const auto margin = static_cast<std::size_t>(std::lround(options.silenceMarginSeconds / grid.hopSeconds()));
    first = first > margin ? first - margin : 0;
    last = std::min(grid.frames - 1, last + margin);
    return SpeechSpan{first, last - first + 1, grid.frameTime(first), grid.frameTime(last)};
}

// The speech frames' magnitudes, compressed, centred and normalized, into `m` (its storage reused).
void features(const Audio& audio, const FrameGrid& grid, const SpeechSpan& speech, const AlignOptions& options,
              FeatureMatrix& m) {
    m.rows = computeSpectrogramInto(audio, grid, speech.firstFrame, speech.frames, m.data);
    m.dims = grid.bins;
    const float peak = *std::max_element(m.data.begin(), m.data.end());
    if (options.compression > 0 && peak > 0) {
        const auto scale = static_cast<float>(options.compression / peak);
        for (float& v : m.data) {
            v = std::log(1.0f + scale * v); // logf: several times faster than log1pf, ample for x·c ≥ 0
        }
    }
    if (options.subtractMean) {
        std::vector<double> mean(m.dims, 0.0);
        for (std::size_t i = 0; i < m.rows; ++i) {
            for (std::size_t k = 0; k < m.dims; ++k) {
                mean[k] += m.row(i)[k];
            }
        }
        std::vector<float> meanF(m.dims);
        for (std::size_t k = 0; k < m.dims; ++k) {
            meanF[k] = static_cast<float>(mean[k] / static_cast<double>(m.rows));
        }
        for (std::size_t i = 0; i < m.rows; ++i) {
            for (std::size_t k = 0; k < m.dims; ++k) {
                m.row(i)[k] -= meanF[k];
            }
        }
    }
    normalizeRows(m);
}

// Subject frame j maps to the mean reference frame the path pairs with it; outside speech, unit rate.
Result<TimeMap> buildMap(const Alignment& a, const FrameGrid& reference, const FrameGrid& subject) {
    std::vector<double> x, y;
    const auto push = [&](double sx, double ry) {
        if (x.empty() || sx > x.back()) {
            x.push_back(sx);
            y.push_back(std::max(ry, y.empty() ? ry : y.back()));
        }
    };
    const double r0 = a.referenceSpeech.begin;
    const double s0 = a.subjectSpeech.begin;
    push(0.0, std::max(0.0, r0 - s0));
    if (s0 > r0) {
        push(s0 - r0, 0.0);
    }
    const std::vector<PathPoint>& path = a.dtw.path;
    for (std::size_t k = 0; k < path.size();) {
        const std::uint32_t column = path[k].column;
        double sum = 0;
        std::size_t count = 0;
        for (; k < path.size() && path[k].column == column; ++k) {
            sum += path[k].row;
            ++count;
        }
        const double row = sum / static_cast<double>(count) + static_cast<double>(a.referenceSpeech.firstFrame);
        const double rt = (row * static_cast<double>(reference.hop) + 0.5 * static_cast<double>(reference.window)) /
                          reference.sampleRate;
        push(subject.frameTime(a.subjectSpeech.firstFrame + column), rt);
    }
    const double r1 = a.referenceSpeech.end;
    const double s1 = a.subjectSpeech.end;
    if (a.subjectDuration - s1 > a.referenceDuration - r1) {
        push(s1 + (a.referenceDuration - r1), a.referenceDuration);
    }
    push(a.subjectDuration, std::min(a.referenceDuration, r1 + (a.subjectDuration - s1)));
    return TimeMap::fromKnots(std::move(x), std::move(y));
}

CostPreview preview(const FeatureMatrix& a, const FeatureMatrix& b, std::size_t size) {
    CostPreview p;
    p.rows = std::min(size, a.rows);
    p.columns = std::min(size, b.rows);
    p.cost.resize(p.rows * p.columns);
    for (std::size_t r = 0; r < p.rows; ++r) {
        const float* x = a.row(r * a.rows / p.rows);
        for (std::size_t c = 0; c < p.columns; ++c) {
            const float* y = b.row(c * b.rows / p.columns);
            float dot = 0;
            for (std::size_t k = 0; k < a.dims; ++k) {
                dot += x[k] * y[k];
            }
            p.cost[r * p.columns + c] = std::max(0.0f, 1.0f - dot);
        }
    }
    return p;
}

} // namespace

Result<Alignment> alignAudio(const Audio& reference, const Audio& subject, const AlignOptions& options) {
    Aligner aligner(options);
    return aligner.align(reference, subject);
}

Result<Alignment> Aligner::align(const Audio& reference, const Audio& subject) {
    const AlignOptions& options = options_;
    if (!(options.maxWarp >= 1) || !(options.silenceDb > 0) || !(options.silenceMarginSeconds >= 0) ||
        !(options.compression >= 0) || !(options.bandSeconds >= 0) || !(options.analysisRate >= 0)) {
        return makeError("alignment options out of range: the warp limit must be ≥ 1, the silence threshold > 0, "
                         "and the margin, compression, band and analysis rate ≥ 0");
    }
    VKFACE_TRY(checkSamples(reference, "reference"));
    VKFACE_TRY(checkSamples(subject, "subject"));
    const double rate = options.analysisRate > 0 ? options.analysisRate : reference.sampleRate;
    if (rate < 8000) {
        return makeError(fmt::format("an analysis rate of {} Hz is too low for speech; use 8000 Hz or more", rate));
    }

    Alignment a;
    a.referenceDuration = reference.duration();
    a.subjectDuration = subject.duration();
    Clock::time_point start = Clock::now();
    std::optional<Audio> refStorage, subStorage;
    VKFACE_ASSIGN(const Audio* ref, atRate(reference, rate, refStorage));
    VKFACE_ASSIGN(const Audio* sub, atRate(subject, rate, subStorage));
    a.seconds.resample = secondsSince(start);

    start = Clock::now();
    VKFACE_ASSIGN(const FrameGrid refGrid, frameGrid(*ref, options.stft, "reference"));
    VKFACE_ASSIGN(const FrameGrid subGrid, frameGrid(*sub, options.stft, "subject"));
    VKFACE_ASSIGN(a.referenceSpeech, findSpeech(refGrid, frameEnergyDb(*ref, refGrid), options, "reference"));
    VKFACE_ASSIGN(a.subjectSpeech, findSpeech(subGrid, frameEnergyDb(*sub, subGrid), options, "subject"));
    a.hopSeconds = refGrid.hopSeconds();

    const double refSpeech = static_cast<double>(a.referenceSpeech.frames);
    const double subSpeech = static_cast<double>(a.subjectSpeech.frames);
    if (std::max(refSpeech, subSpeech) > options.maxWarp * std::min(refSpeech, subSpeech)) {
        return makeError(fmt::format(
            "the speech lasts {:.2f} s in the reference and {:.2f} s in the subject: more than {:.1f}× apart, "
            "which no plausible change of pace explains; check that both say the same sentence (or raise --max-warp)",
            refSpeech * a.hopSeconds, subSpeech * a.hopSeconds, options.maxWarp));
    }
    const FeatureMatrix& refFeatures = referenceFeatures_;
    const FeatureMatrix& subFeatures = subjectFeatures_;
    features(*ref, refGrid, a.referenceSpeech, options, referenceFeatures_);
    features(*sub, subGrid, a.subjectSpeech, options, subjectFeatures_);
    a.seconds.stft = secondsSince(start);

    start = Clock::now();
    DtwOptions dtw = options.dtw;
    if (options.bandSeconds > 0) {
        dtw.bandRadius =
            std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(options.bandSeconds / a.hopSeconds)));
    }
    VKFACE_ASSIGN(a.dtw, alignSequences(refFeatures, subFeatures, dtw, &dtw_));
    a.seconds.dtw = secondsSince(start);

    a.featureDims = refFeatures.dims;
    const std::size_t resampled =
        (refStorage ? refStorage->samples.size() : 0) + (subStorage ? subStorage->samples.size() : 0);
    a.peakBytes = sizeof(float) * (resampled + refGrid.frames + subGrid.frames + refFeatures.data.size() +
                                   subFeatures.data.size()) +
                  a.dtw.peakBytes;
    VKFACE_ASSIGN(a.subjectToReference, buildMap(a, refGrid, subGrid));
    if (options.previewSize > 0) {
        a.preview = preview(refFeatures, subFeatures, options.previewSize);
    }
    return a;
}

} // namespace vkface::align
