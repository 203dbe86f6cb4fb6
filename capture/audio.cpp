#include "capture/audio.hpp"

#include "capture/clock.hpp"

#include <alsa/asoundlib.h>
#include <cerrno>
#include <fmt/format.h>

namespace vkface::capture {

struct AlsaAudio::Pcm {
    snd_pcm_t* handle = nullptr;
    ~Pcm() {
        if (handle != nullptr) {
            snd_pcm_close(handle);
        }
    }
};

AlsaAudio::AlsaAudio(AlsaOptions options)
    : options_(std::move(options))
    , backoff_(options_.reconnect) {}
AlsaAudio::~AlsaAudio() = default;

Result<std::unique_ptr<AlsaAudio>> AlsaAudio::open(AlsaOptions options) {
    if (options.sampleRate == 0 || options.channels == 0 || options.chunkFrames == 0) {
        return makeError("audio capture needs a sample rate, a channel count and a chunk size above zero");
    }
    std::unique_ptr<AlsaAudio> audio(new AlsaAudio(std::move(options)));
    VKFACE_TRY(audio->connect());
    return audio;
}

Result<void> AlsaAudio::connect() {
    auto pcm = std::make_unique<Pcm>();
    int r = snd_pcm_open(&pcm->handle, options_.device.c_str(), SND_PCM_STREAM_CAPTURE, SND_PCM_NONBLOCK);
    if (r < 0) {
        pcm->handle = nullptr;
        return makeError(fmt::format("cannot open the microphone (ALSA capture device '{}'): {}; is a sound card or "
                                     "USB microphone connected? `arecord -l` lists capture devices, and --audio "
                                     "none records without sound",
                                     options_.device, snd_strerror(r)));
    }
    // Half a second of buffer rides out a busy writer; the chunk size sets the latency.
    r = snd_pcm_set_params(pcm->handle, SND_PCM_FORMAT_S16_LE, SND_PCM_ACCESS_RW_INTERLEAVED, options_.channels,
                           options_.sampleRate, /*soft_resample=*/1, /*latency us=*/500000);
    if (r < 0) {
        return makeError(fmt::format("the microphone '{}' refuses {} Hz, {} channel(s), 16-bit: {}", options_.device,
                                     options_.sampleRate, options_.channels, snd_strerror(r)));
    }
    if ((r = snd_pcm_start(pcm->handle)) < 0) {
        return makeError(fmt::format("cannot start the microphone '{}': {}", options_.device, snd_strerror(r)));
    }
    pcm_ = std::move(pcm);
    return {};
}

Result<SourceEvent> AlsaAudio::next(AudioChunk& chunk) {
    const std::int64_t deadline = monotonicNs() + options_.waitMs * kNsPerMs;
    for (;;) {
        if (!pcm_ && !backoff_.retry(
                         deadline, [this] { return connect(); }, lastProblem_, stats_.reconnects)) {
            return SourceEvent::Idle;
        }
        const std::int64_t now = monotonicNs();
        if (now >= deadline) {
            return SourceEvent::Idle;
        }
        const int ready = snd_pcm_wait(pcm_->handle, static_cast<int>((deadline - now) / kNsPerMs) + 1);
        chunk.samples.resize(static_cast<std::size_t>(options_.chunkFrames) * options_.channels);
        const snd_pcm_sframes_t n =
            ready < 0 ? ready : snd_pcm_readi(pcm_->handle, chunk.samples.data(), options_.chunkFrames);
        if (n == -EAGAIN || n == 0) {
            continue;
        }
        if (n == -EPIPE || n == -ESTRPIPE) {
            // Overrun (we fell behind) or a suspend: samples were lost. Restart the stream.
            lastProblem_ = n == -EPIPE ? "audio overrun: samples lost" : "audio suspended";
            if (snd_pcm_recover(pcm_->handle, static_cast<int>(n), /*silent=*/1) < 0 ||
                snd_pcm_start(pcm_->handle) < 0) {
                pcm_.reset();
                backoff_.start(monotonicNs());
            }
            ++stats_.gaps;
            return SourceEvent::Gap;
        }
        if (n < 0) {
            lastProblem_ = fmt::format("lost the microphone ({}); reconnecting", snd_strerror(static_cast<int>(n)));
            pcm_.reset();
            backoff_.start(monotonicNs());
            ++stats_.gaps;
            return SourceEvent::Gap;
        }
        snd_pcm_sframes_t delay = 0;
        if (snd_pcm_delay(pcm_->handle, &delay) < 0) {
            delay = 0;
        }
        const auto frames = static_cast<std::int64_t>(n);
        chunk.samples.resize(static_cast<std::size_t>(frames) * options_.channels);
        chunk.sampleRate = options_.sampleRate;
        chunk.channels = options_.channels;
        chunk.timeNs = monotonicNs() - (static_cast<std::int64_t>(delay) + frames) * kNsPerSecond / options_.sampleRate;
        ++stats_.delivered;
        return SourceEvent::Frame;
    }
}

std::string AlsaAudio::describe() const {
    std::string text = fmt::format("microphone '{}' (ALSA), {} Hz, {} channel(s)", options_.device, options_.sampleRate,
                                   options_.channels);
    if (!pcm_) {
        text += " [disconnected]";
    }
    if (!lastProblem_.empty()) {
        text += " (" + lastProblem_ + ")";
    }
    return text;
}

Result<AudioTrack> readAudioTrack(const SessionReader& session) {
    VKFACE_ASSIGN(StreamReader reader, StreamReader::open(session, StreamId::Audio));
    AudioTrack track;
    Record record;
    AudioChunk chunk;
    bool afterGap = false;
    for (;;) {
        VKFACE_ASSIGN(bool more, reader.next(record));
        if (!more) {
            break;
        }
        if (record.type == RecordType::Gap) {
            afterGap = true;
            continue;
        }
        VKFACE_TRY(decodeAudio(record, chunk));
        if (track.sampleRate == 0) {
            track.startNs = chunk.timeNs;
            track.sampleRate = chunk.sampleRate;
            track.channels = chunk.channels;
        } else if (chunk.sampleRate != track.sampleRate || chunk.channels != track.channels) {
            return makeError(fmt::format("the audio of {} changes format mid-stream ({} Hz, {} ch after {} Hz, {} ch)",
                                         session.folder().string(), chunk.sampleRate, chunk.channels, track.sampleRate,
                                         track.channels));
        }
        const auto endNs = track.startNs + static_cast<std::int64_t>(track.frames()) * kNsPerSecond / track.sampleRate;
        const std::int64_t lateNs = chunk.timeNs - endNs;
        if (lateNs > 20 * kNsPerMs || (afterGap && lateNs > 0)) {
            const auto silence = static_cast<std::uint64_t>(lateNs * track.sampleRate / kNsPerSecond);
            track.samples.insert(track.samples.end(), silence * track.channels, std::int16_t{0});
            track.silenceFrames += silence;
        }
        afterGap = false;
        track.samples.insert(track.samples.end(), chunk.samples.begin(), chunk.samples.end());
    }
    return track;
}

} // namespace vkface::capture
