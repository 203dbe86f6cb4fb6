#include "core/audio_file.hpp"

#include "core/files.hpp"

#include <algorithm>
#include <fmt/format.h>
#include <sndfile.h>
#include <string>
#include <vector>

namespace vkface {
namespace {

sf_count_t writeFrames(SNDFILE* file, std::span<const std::int16_t> samples, sf_count_t frames) {
    return sf_writef_short(file, samples.data(), frames);
}

sf_count_t writeFrames(SNDFILE* file, std::span<const float> samples, sf_count_t frames) {
    // libsndfile would wrap out-of-range floats around instead of saturating them.
    std::vector<float> clipped(samples.size());
    std::transform(samples.begin(), samples.end(), clipped.begin(), [](float s) { return std::clamp(s, -1.0f, 1.0f); });
    return sf_writef_float(file, clipped.data(), frames);
}

template <class Sample>
Result<void> writeWavFile(const std::filesystem::path& path, std::span<const Sample> interleaved, WavFormat format) {
    if (format.sampleRate == 0 || format.channels == 0) {
        return makeError(fmt::format("cannot write {}: the audio has no sample rate or no channels ({} Hz, {} "
                                     "channel(s))",
                                     path.string(), format.sampleRate, format.channels));
    }
    VKFACE_CHECK_MSG(interleaved.size() % format.channels == 0, "audio samples are not a whole number of frames");
    return replaceFileWith(path, [&](const std::filesystem::path& partial) -> Result<void> {
        SF_INFO info{};
        info.samplerate = static_cast<int>(format.sampleRate);
        info.channels = static_cast<int>(format.channels);
        info.format = SF_FORMAT_WAV | SF_FORMAT_PCM_16;
        SNDFILE* file = sf_open(partial.c_str(), SFM_WRITE, &info);
        if (file == nullptr) {
            return makeError(fmt::format("cannot write {}: {} (is the folder there and writable?)", path.string(),
                                         sf_strerror(nullptr)));
        }
        const auto frames = static_cast<sf_count_t>(interleaved.size() / format.channels);
        const sf_count_t written = writeFrames(file, interleaved, frames);
        const std::string reason = sf_strerror(file);
        // sf_close writes the header's final sizes: a failure there leaves a broken file too.
        const int closed = sf_close(file);
        if (written != frames || closed != 0) {
            return makeError(fmt::format("writing {} failed after {} of {} frames: {} (is the disk full?)",
                                         path.string(), written, frames,
                                         written != frames ? reason : sf_error_number(closed)));
        }
        return {};
    });
}

} // namespace

Result<void> writeWav(const std::filesystem::path& path, std::span<const std::int16_t> interleaved, WavFormat format) {
    return writeWavFile(path, interleaved, format);
}

Result<void> writeWav(const std::filesystem::path& path, std::span<const float> interleaved, WavFormat format) {
    return writeWavFile(path, interleaved, format);
}

} // namespace vkface
