// Writing a WAV file whole or not at all (core/audio_file.hpp), read back with libsndfile.
#include "core/audio_file.hpp"

#include "core/files.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>
#include <sndfile.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <vector>

namespace vkface {
namespace {

struct WavContents {
    SF_INFO info{};
    std::vector<std::int16_t> samples;
};

WavContents readWav(const std::filesystem::path& path) {
    WavContents wav;
    SNDFILE* file = sf_open(path.c_str(), SFM_READ, &wav.info);
    EXPECT_NE(file, nullptr) << path << ": " << sf_strerror(nullptr);
    if (file != nullptr) {
        wav.samples.resize(static_cast<std::size_t>(wav.info.frames * wav.info.channels));
        EXPECT_EQ(sf_readf_short(file, wav.samples.data(), wav.info.frames), wav.info.frames);
        sf_close(file);
    }
    return wav;
}

std::size_t entries(const std::filesystem::path& folder) {
    return static_cast<std::size_t>(std::distance(std::filesystem::directory_iterator(folder), {}));
}

// Interleaved 16-bit samples come back exactly, with their rate and channel count, and replace the old file.
TEST(WriteWav, SixteenBitSamplesRoundTripExactlyAndReplaceTheOldFile) {
    testing::TempDir dir;
    const auto path = dir / "take.wav";
    ASSERT_TRUE(writeWav(path, std::vector<std::int16_t>{1, 2, 3}, {.sampleRate = 8000, .channels = 1}));
    std::vector<std::int16_t> stereo;
    for (int i = 0; i < 2 * 1013; ++i) {
        stereo.push_back(static_cast<std::int16_t>((i * 7919) % 65536 - 32768));
    }
    Result<void> written = writeWav(path, stereo, {.sampleRate = 48000, .channels = 2});
    ASSERT_TRUE(written) << written.error().message;
    const WavContents back = readWav(path);
    EXPECT_EQ(back.info.samplerate, 48000);
    EXPECT_EQ(back.info.channels, 2);
    EXPECT_EQ(back.info.format, SF_FORMAT_WAV | SF_FORMAT_PCM_16);
    EXPECT_EQ(back.samples, stereo);
    EXPECT_EQ(entries(dir.path()), 1u) << "a temporary file was left";
}

// Float samples are full scale at ±1; beyond it they saturate instead of wrapping around.
TEST(WriteWav, FloatSamplesAreScaledAndClipped) {
    testing::TempDir dir;
    const auto path = dir / "clip.wav";
    const std::vector<float> samples{0.0f, 0.5f, -0.5f, 1.0f, -1.0f, 3.0f, -7.5f};
    ASSERT_TRUE(writeWav(path, samples, {.sampleRate = 16000}));
    const WavContents back = readWav(path);
    EXPECT_EQ(back.info.channels, 1);
    ASSERT_EQ(back.samples.size(), samples.size());
    for (std::size_t i = 0; i < samples.size(); ++i) {
        const double want = std::clamp(samples[i], -1.0f, 1.0f) * 32767.0;
        EXPECT_NEAR(back.samples[i], want, 1.0) << "sample " << i;
    }
    EXPECT_GE(back.samples[5], 32766);
    EXPECT_LE(back.samples[6], -32767);
}

// A write that fails halfway (the file size limit, as a full disk would) names the file and leaves the old
// contents and no temporary file.
TEST(WriteWav, AFailedWriteKeepsTheOldFileAndLeavesNoTemporaryOne) {
    testing::TempDir dir;
    const auto path = dir / "session.wav";
    const std::vector<std::int16_t> old(100, 42);
    ASSERT_TRUE(writeWav(path, old, {.sampleRate = 48000}));
    Result<void> written;
    const std::vector<std::int16_t> longer(48000, 7);
    testing::withFileSizeLimit(8192, [&] { written = writeWav(path, longer, {.sampleRate = 48000}); });
    ASSERT_FALSE(written);
    EXPECT_NE(written.error().message.find(path.string()), std::string::npos) << written.error().message;
    EXPECT_EQ(readWav(path).samples, old);
    EXPECT_EQ(entries(dir.path()), 1u) << "a temporary file was left";
}

TEST(WriteWav, NoSampleRateOrAMissingFolderIsAnError) {
    testing::TempDir dir;
    Result<void> noRate = writeWav(dir / "a.wav", std::vector<std::int16_t>{}, {.sampleRate = 0});
    ASSERT_FALSE(noRate);
    EXPECT_NE(noRate.error().message.find("no sample rate"), std::string::npos) << noRate.error().message;
    Result<void> missing = writeWav(dir / "no-such-folder" / "a.wav", std::vector<float>{0.1f}, {.sampleRate = 8000});
    ASSERT_FALSE(missing);
    EXPECT_NE(missing.error().message.find("no-such-folder"), std::string::npos) << missing.error().message;
    EXPECT_EQ(entries(dir.path()), 0u);
}

} // namespace
} // namespace vkface
