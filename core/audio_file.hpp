// Writing a WAV file whole or not at all (signed 16-bit PCM, what sox and every player read): libsndfile
// writes a temporary file beside the target, which is then renamed over it (files.hpp replaceFileWith). The
// one WAV writer of the project: a session's exported audio (capture/) and the aligner's audio (align/) both
// go through it. Its own library, vkface_core_audio, so that vkface_core needs no libsndfile.
#pragma once

#include "core/result.hpp"

#include <cstdint>
#include <filesystem>
#include <span>

namespace vkface {

struct WavFormat {
    std::uint32_t sampleRate = 0; // Hz
    std::uint32_t channels = 1;   // the samples are interleaved, one frame of `channels` samples after another
};

// Writes `interleaved` (a whole number of frames; none makes a valid, empty file) to `path`. Float samples
// are full scale at ±1 and clipped there. On any failure the previous file stays as it was and the error
// names the path and libsndfile's reason.
Result<void> writeWav(const std::filesystem::path& path, std::span<const std::int16_t> interleaved, WavFormat format);
Result<void> writeWav(const std::filesystem::path& path, std::span<const float> interleaved, WavFormat format);

} // namespace vkface
