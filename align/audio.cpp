#include "align/audio.hpp"

#include <samplerate.h>
#include <sndfile.h>

#include <cmath>
#include <fmt/format.h>
#include <memory>

namespace vkface::align {

namespace {

struct SndfileCloser {
    void operator()(SNDFILE* file) const { sf_close(file); }
};
using SndfileHandle = std::unique_ptr<SNDFILE, SndfileCloser>;

} // namespace

Result<Audio> readAudio(const std::filesystem::path& path) {
    SF_INFO info{};
    SndfileHandle file(sf_open(path.c_str(), SFM_READ, &info));
    if (!file) {
        return makeError(fmt::format("cannot read audio file {}: {} (WAV, FLAC, Ogg and AIFF are supported)",
                                     path.string(), sf_strerror(nullptr)));
    }
    if (info.channels < 1 || info.samplerate < 1) {
        return makeError(
            fmt::format("audio file {} declares {} channels at {} Hz", path.string(), info.channels, info.samplerate));
    }
    const auto channels = static_cast<std::size_t>(info.channels);
    std::vector<float> interleaved(static_cast<std::size_t>(info.frames) * channels);
    const sf_count_t read = sf_readf_float(file.get(), interleaved.data(), info.frames);
    if (read != info.frames) {
        return makeError(fmt::format("audio file {} is truncated: read {} of {} frames ({})", path.string(), read,
                                     info.frames, sf_strerror(file.get())));
    }
    Audio audio;
    audio.sampleRate = info.samplerate;
    audio.samples.resize(static_cast<std::size_t>(info.frames));
    const float scale = 1.0f / static_cast<float>(channels);
    for (std::size_t i = 0; i < audio.samples.size(); ++i) {
        float sum = 0.0f;
        for (std::size_t c = 0; c < channels; ++c) {
            sum += interleaved[i * channels + c];
        }
        audio.samples[i] = sum * scale;
    }
    return audio;
}

WavFormat wavFormat(const Audio& audio) {
    return {.sampleRate = static_cast<std::uint32_t>(std::lround(audio.sampleRate)), .channels = 1};
}

Result<Audio> resample(const Audio& audio, double sampleRate) {
    VKFACE_CHECK(audio.sampleRate > 0 && sampleRate > 0);
    if (audio.sampleRate == sampleRate || audio.samples.empty()) {
        Audio same = audio;
        same.sampleRate = sampleRate;
        return same;
    }
    const double ratio = sampleRate / audio.sampleRate;
    if (ratio < 1.0 / 256 || ratio > 256) {
        return makeError(fmt::format("cannot resample from {} Hz to {} Hz (libsamplerate converts ratios up to 256)",
                                     audio.sampleRate, sampleRate));
    }
    Audio out;
    out.sampleRate = sampleRate;
    out.samples.resize(static_cast<std::size_t>(std::ceil(static_cast<double>(audio.samples.size()) * ratio)) + 1);
    SRC_DATA data{};
    data.data_in = audio.samples.data();
    data.input_frames = static_cast<long>(audio.samples.size());
    data.data_out = out.samples.data();
    data.output_frames = static_cast<long>(out.samples.size());
    data.src_ratio = ratio;
    if (const int error = src_simple(&data, SRC_SINC_FASTEST, 1); error != 0) {
        return makeError(fmt::format("resampling from {} Hz to {} Hz failed: {}", audio.sampleRate, sampleRate,
                                     src_strerror(error)));
    }
    out.samples.resize(static_cast<std::size_t>(data.output_frames_gen));
    return out;
}

} // namespace vkface::align
