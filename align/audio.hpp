// Audio as the aligner sees it: one channel of float samples in [-1, 1] at a known rate. Files are read
// with libsndfile (WAV, FLAC, Ogg/Vorbis, AIFF, ... whatever it was built with); several channels are
// mixed down to one. Rates are reconciled by resampling with libsamplerate, never by rejecting a file. WAV
// files are written by core/audio_file.hpp.
#pragma once

#include "core/audio_file.hpp"
#include "core/result.hpp"

#include <filesystem>
#include <vector>

namespace vkface::align {

struct Audio {
    std::vector<float> samples;
    double sampleRate = 0; // Hz

    double duration() const { return sampleRate > 0 ? static_cast<double>(samples.size()) / sampleRate : 0.0; }
};

// Reads a whole file. A file with no samples is returned as such (callers decide whether that is an error).
Result<Audio> readAudio(const std::filesystem::path& path);

// The WAV format of `audio` (one channel, the rate rounded to whole hertz): writeWav(path, audio.samples,
// wavFormat(audio)).
WavFormat wavFormat(const Audio& audio);

// Band-limited conversion to `sampleRate` (libsamplerate's fastest sinc converter: ample for analysis).
// Returns a copy when the rate already matches.
Result<Audio> resample(const Audio& audio, double sampleRate);

} // namespace vkface::align
