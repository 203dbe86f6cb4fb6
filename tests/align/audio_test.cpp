#include "align/audio.hpp"
#include "align/spectrogram.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>
#include <sndfile.h>

#include <cmath>
#include <fstream>
#include <numbers>

namespace vkface::align {
namespace {

Audio sine(double hz, double seconds, double rate, float amplitude = 0.5f) {
    Audio a;
    a.sampleRate = rate;
    a.samples.resize(static_cast<std::size_t>(seconds * rate));
    for (std::size_t i = 0; i < a.samples.size(); ++i) {
        a.samples[i] =
            amplitude * static_cast<float>(std::sin(2 * std::numbers::pi * hz * static_cast<double>(i) / rate));
    }
    return a;
}

std::size_t peakBin(const Spectrogram& s, std::size_t frame) {
    const float* row = s.magnitude.data() + frame * s.grid.bins;
    return static_cast<std::size_t>(std::max_element(row, row + s.grid.bins) - row);
}

Spectrogram spectrogramOf(const Audio& a, const StftOptions& options = {}) {
    return computeSpectrogram(a, frameGrid(a, options, "test").value());
}

TEST(Audio, WavRoundTripKeepsRateAndSamples) {
    testing::TempDir dir;
    const Audio a = sine(440, 0.25, 22050);
    ASSERT_TRUE(writeWav(dir / "a.wav", a.samples, wavFormat(a)).ok());
    const Result<Audio> b = readAudio(dir / "a.wav");
    ASSERT_TRUE(b.ok()) << b.error().message;
    EXPECT_EQ(b->sampleRate, 22050);
    ASSERT_EQ(b->samples.size(), a.samples.size());
    for (std::size_t i = 0; i < a.samples.size(); ++i) {
        ASSERT_NEAR(b->samples[i], a.samples[i], 1.0 / 32768 + 1e-6) << i;
    }
}

TEST(Audio, StereoFlacIsMixedDownToMono) {
    testing::TempDir dir;
    SF_INFO info{};
    info.samplerate = 16000;
    info.channels = 2;
    info.format = SF_FORMAT_FLAC | SF_FORMAT_PCM_16;
    const std::string path = (dir / "s.flac").string();
    SNDFILE* file = sf_open(path.c_str(), SFM_WRITE, &info);
    ASSERT_NE(file, nullptr) << sf_strerror(nullptr);
    const float frames[] = {0.5f, -0.5f, 0.25f, 0.75f, 1.0f, 0.0f};
    ASSERT_EQ(sf_writef_float(file, frames, 3), 3);
    sf_close(file);
    const Result<Audio> a = readAudio(path);
    ASSERT_TRUE(a.ok()) << a.error().message;
    ASSERT_EQ(a->samples.size(), 3u);
    EXPECT_NEAR(a->samples[0], 0.0f, 1e-4);
    EXPECT_NEAR(a->samples[1], 0.5f, 1e-4);
    EXPECT_NEAR(a->samples[2], 0.5f, 1e-4);
}

TEST(Audio, UnreadableFilesAreNamedInTheError) {
    testing::TempDir dir;
    Result<Audio> r = readAudio(dir / "missing.wav");
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("missing.wav"), std::string::npos) << r.error().message;
    std::ofstream(dir / "text.wav") << "this is not audio";
    r = readAudio(dir / "text.wav");
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("cannot read audio file"), std::string::npos) << r.error().message;
}

// A WAV file cut short after writing: its header claims more samples than it holds. libsndfile reads what is
// there without complaint; readAudio refuses it, naming the file.
TEST(Audio, AHeaderClaimingMoreThanTheFileHoldsIsAnError) {
    testing::TempDir dir;
    const Audio a = sine(440, 0.1, 16000);
    ASSERT_TRUE(writeWav(dir / "cut.wav", a.samples, wavFormat(a)).ok());
    std::filesystem::resize_file(dir / "cut.wav", std::filesystem::file_size(dir / "cut.wav") - 200);
    const Result<Audio> r = readAudio(dir / "cut.wav");
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("cut.wav is truncated"), std::string::npos) << r.error().message;
}

// A 16-bit PCM WAV file written byte by byte, with the header's rate and channel count as given.
void writeRawWav(const std::filesystem::path& path, std::uint32_t rate, std::uint16_t channels, std::uint32_t frames) {
    std::string bytes;
    auto u32 = [&](std::uint32_t v) {
        for (int i = 0; i < 4; ++i) {
            bytes += static_cast<char>((v >> (8 * i)) & 0xff);
        }
    };
    auto u16 = [&](std::uint16_t v) {
        bytes += static_cast<char>(v & 0xff);
        bytes += static_cast<char>(v >> 8);
    };
    const std::uint32_t data = frames * channels * 2;
    bytes += "RIFF";
    u32(36 + data);
    bytes += "WAVEfmt ";
    u32(16);
    u16(1);
    u16(channels);
    u32(rate);
    u32(rate * channels * 2);
    u16(static_cast<std::uint16_t>(channels * 2));
    u16(16);
    bytes += "data";
    u32(data);
    bytes += std::string(data, '\0');
    std::ofstream(path, std::ios::binary) << bytes;
}

TEST(Audio, ARatePastTheLimitIsAnError) {
    testing::TempDir dir;
    writeRawWav(dir / "fast.wav", 2'000'000, 1, 4);
    const Result<Audio> r = readAudio(dir / "fast.wav");
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("fast.wav"), std::string::npos) << r.error().message;
    writeRawWav(dir / "ok.wav", 48'000, 2, 4);
    const Result<Audio> ok = readAudio(dir / "ok.wav");
    ASSERT_TRUE(ok.ok()) << ok.error().message;
    EXPECT_EQ(ok->samples.size(), 4u);
}

TEST(Audio, ResamplingKeepsDurationAndPitch) {
    const Audio a = sine(1000, 1.0, 22050);
    const Result<Audio> b = resample(a, 16000);
    ASSERT_TRUE(b.ok()) << b.error().message;
    EXPECT_EQ(b->sampleRate, 16000);
    EXPECT_NEAR(static_cast<double>(b->samples.size()), 16000.0, 2.0);
    const Spectrogram s = spectrogramOf(b.value());
    // 1000 Hz at 16 kHz with a 512-point FFT: bin 32.
    EXPECT_EQ(peakBin(s, s.frames / 2), 32u);
}

TEST(Spectrogram, FramesBinsAndEnergyFollowTheOptions) {
    const Audio a = sine(2000, 1.0, 16000, 1.0f);
    StftOptions options; // 25 ms window (400 samples), 10 ms hop, FFT 512, up to 8 kHz
    const FrameGrid g = frameGrid(a, options, "sine").value();
    EXPECT_EQ(g.window, 400u);
    EXPECT_EQ(g.hop, 160u);
    EXPECT_EQ(g.fftSize, 512u);
    EXPECT_EQ(g.bins, 257u);
    EXPECT_EQ(g.frames, 1 + (16000u - 400u) / 160u);
    EXPECT_NEAR(g.frameTime(0), 0.0125, 1e-12);
    const Spectrogram s = computeSpectrogram(a, g);
    EXPECT_EQ(s.frames, g.frames);
    EXPECT_EQ(peakBin(s, 10), 64u);
    // A full-scale sine has mean power 1/2: -3 dBFS.
    EXPECT_NEAR(frameEnergyDb(a, g)[10], -3.01, 0.05);

    // A range of frames is the same as those rows of the whole.
    const Spectrogram part = computeSpectrogram(a, g, 20, 5);
    ASSERT_EQ(part.frames, 5u);
    for (std::size_t k = 0; k < part.magnitude.size(); ++k) {
        ASSERT_EQ(part.magnitude[k], s.magnitude[20 * g.bins + k]);
    }
    EXPECT_EQ(computeSpectrogram(a, g, g.frames - 2, 10).frames, 2u);

    options.maxFrequency = 4000;
    EXPECT_EQ(frameGrid(a, options, "sine")->bins, 129u);
}

TEST(Spectrogram, BadOptionsAreErrors) {
    const Audio a = sine(2000, 0.1, 16000);
    StftOptions options;
    options.fftSize = 256; // shorter than the 400-sample window
    Result<FrameGrid> g = frameGrid(a, options, "subject");
    ASSERT_FALSE(g.ok());
    EXPECT_NE(g.error().message.find("subject: FFT size 256 is shorter than the window"), std::string::npos);
    options = {};
    options.hopSeconds = 0;
    EXPECT_FALSE(frameGrid(a, options, "subject").ok());
    options = {};
    options.maxFrequency = 10;
    EXPECT_FALSE(frameGrid(a, options, "subject").ok());
    const Audio tiny = sine(100, 0.01, 16000); // shorter than one window: no frames, no error here
    EXPECT_EQ(frameGrid(tiny, {}, "subject")->frames, 0u);
}

} // namespace
} // namespace vkface::align
