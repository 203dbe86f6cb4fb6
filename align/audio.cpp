#include "align/audio.hpp"

#include <samplerate.h>
#include <sndfile.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fmt/format.h>
#include <fstream>
#include <memory>

namespace vkface::align {

namespace {

struct SndfileCloser {
    void operator()(SNDFILE* file) const { sf_close(file); }
};
using SndfileHandle = std::unique_ptr<SNDFILE, SndfileCloser>;

// Limits on what a header may claim, checked before anything is allocated: libsndfile's own channel limit,
// rates up to 1 MHz (studio audio stops at 768 kHz), and 2^31 frames (over 12 hours at 48 kHz).
constexpr int kMaxChannels = 1024;
constexpr int kMaxSampleRate = 1'000'000;
constexpr sf_count_t kMaxFrames = sf_count_t{1} << 31;
constexpr std::size_t kReadBlockSamples = 1 << 16; // samples of all channels read at a time

std::uint32_t le32(const char* p) {
    std::uint32_t v = 0;
    for (int i = 3; i >= 0; --i) {
        v = (v << 8) | static_cast<unsigned char>(p[i]);
    }
    return v;
}

// libsndfile reads a WAV file whose data chunk claims more bytes than the file holds as a shorter file,
// silently; here that is an error (the file was cut short). 0 and 0xFFFFFFFF are the sizes streaming
// writers leave when they cannot seek back, and mean "to the end of the file".
Result<void> checkWavDataSize(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    char riff[12];
    if (!in.read(riff, sizeof(riff)) || std::memcmp(riff, "RIFF", 4) != 0 || std::memcmp(riff + 8, "WAVE", 4) != 0) {
        return {}; // not a RIFF WAVE file: libsndfile's checks apply
    }
    std::error_code ec;
    const std::uintmax_t fileSize = std::filesystem::file_size(path, ec);
    if (ec) {
        return {};
    }
    std::uintmax_t offset = sizeof(riff);
    char chunk[8];
    while (offset + sizeof(chunk) <= fileSize && in.seekg(static_cast<std::streamoff>(offset)) &&
           in.read(chunk, sizeof(chunk))) {
        const std::uint32_t size = le32(chunk + 4);
        const std::uintmax_t available = fileSize - offset - sizeof(chunk);
        if (std::memcmp(chunk, "data", 4) == 0) {
            if (size != 0 && size != 0xFFFFFFFFu && size > available) {
                return makeError(fmt::format("audio file {} is truncated: its header claims {} bytes of samples but "
                                             "the file holds {}",
                                             path.string(), size, available));
            }
            return {};
        }
        offset += sizeof(chunk) + size + (size & 1u);
    }
    return {};
}

} // namespace

Result<Audio> readAudio(const std::filesystem::path& path) {
    SF_INFO info{};
    SndfileHandle file(sf_open(path.c_str(), SFM_READ, &info));
    if (!file) {
        return makeError(fmt::format("cannot read audio file {}: {} (WAV, FLAC, Ogg and AIFF are supported)",
                                     path.string(), sf_strerror(nullptr)));
    }
    if (info.channels < 1 || info.samplerate < 1 || info.channels > kMaxChannels || info.samplerate > kMaxSampleRate) {
        return makeError(fmt::format("audio file {} declares {} channels at {} Hz (vkface reads 1 to {} channels at "
                                     "1 Hz to {} Hz)",
                                     path.string(), info.channels, info.samplerate, kMaxChannels, kMaxSampleRate));
    }
    if (info.frames < 0 || info.frames > kMaxFrames) {
        return makeError(fmt::format("audio file {} declares {} frames; vkface reads files of up to {} frames",
                                     path.string(), info.frames, kMaxFrames));
    }
    VKFACE_TRY(checkWavDataSize(path));
    // Read in blocks, so what the header claims is never allocated before the samples are there.
    const auto channels = static_cast<std::size_t>(info.channels);
    const auto blockFrames = static_cast<sf_count_t>(std::max<std::size_t>(1, kReadBlockSamples / channels));
    std::vector<float> block(static_cast<std::size_t>(blockFrames) * channels);
    Audio audio;
    audio.sampleRate = info.samplerate;
    const float scale = 1.0f / static_cast<float>(channels);
    sf_count_t total = 0;
    while (total < info.frames) {
        const sf_count_t want = std::min(blockFrames, info.frames - total);
        const sf_count_t read = sf_readf_float(file.get(), block.data(), want);
        if (read <= 0) {
            break;
        }
        for (sf_count_t i = 0; i < read; ++i) {
            float sum = 0.0f;
            for (std::size_t c = 0; c < channels; ++c) {
                sum += block[static_cast<std::size_t>(i) * channels + c];
            }
            if (!std::isfinite(sum)) {
                return makeError(fmt::format("audio file {} holds a sample that is not a number (frame {})",
                                             path.string(), total + i));
            }
            audio.samples.push_back(sum * scale);
        }
        total += read;
    }
    if (total != info.frames) {
        return makeError(fmt::format("audio file {} is truncated: read {} of {} frames ({})", path.string(), total,
                                     info.frames, sf_strerror(file.get())));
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
