// The microphone (ALSA capture, 48 kHz mono signed 16-bit by default) as an AudioSource, and a session's
// audio as one continuous track for alignment and export.
#pragma once

#include "capture/backoff.hpp"
#include "capture/session.hpp"
#include "capture/source.hpp"

#include <cstdint>
#include <memory>
#include <string>

namespace vkface::capture {

struct AlsaOptions {
    std::string device = "default"; // an ALSA PCM name: "default", "hw:1,0", "plughw:CARD=Headset"
    std::uint32_t sampleRate = 48000;
    std::uint32_t channels = 1;
    std::uint32_t chunkFrames = 480; // 10 ms at 48 kHz
    int waitMs = 200;
    BackoffOptions reconnect;
};

// Chunks are stamped from the time they were read minus what is still buffered (snd_pcm_delay), on the
// session clock. An overrun (the reader fell behind) or a lost device yields SourceEvent::Gap; a lost
// device is reopened with backoff.
class AlsaAudio final : public AudioSource {
public:
    static Result<std::unique_ptr<AlsaAudio>> open(AlsaOptions options);
    ~AlsaAudio() override;

    Result<SourceEvent> next(AudioChunk& chunk) override;
    std::string describe() const override;
    SourceStats stats() const override { return stats_; }

private:
    struct Pcm;
    explicit AlsaAudio(AlsaOptions options);
    Result<void> connect();

    AlsaOptions options_;
    std::unique_ptr<Pcm> pcm_;
    Backoff backoff_;
    SourceStats stats_;
    std::string lastProblem_;
};

struct AudioTrack {
    std::int64_t startNs = 0; // the time of sample 0
    std::uint32_t sampleRate = 0;
    std::uint32_t channels = 0;
    std::vector<std::int16_t> samples; // interleaved
    std::uint64_t silenceFrames = 0;   // frames of silence put in for gaps
    std::size_t frames() const { return channels == 0 ? 0 : samples.size() / channels; }
};

// The session's audio chunks end to end; where the recording has a gap, or a chunk starts more than 20 ms
// after the previous one ended, silence fills the time, so frame i lies at startNs + i / sampleRate.
// core/audio_file.hpp writeWav(path, track.samples, {track.sampleRate, track.channels}) exports it.
Result<AudioTrack> readAudioTrack(const SessionReader& session);

} // namespace vkface::capture
