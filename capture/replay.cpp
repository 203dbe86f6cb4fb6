#include "capture/replay.hpp"

#include <fmt/format.h>

namespace vkface::capture {

ReplayClock::ReplayClock(std::int64_t sessionStartNs, double speed, Clock& clock)
    : sessionStartNs_(sessionStartNs)
    , speed_(speed)
    , clock_(clock) {
    VKFACE_CHECK(speed > 0);
}

void ReplayClock::waitFor(std::int64_t recordedNs) {
    std::int64_t due = 0;
    {
        std::lock_guard lock(mutex_);
        if (!wallStartNs_) {
            wallStartNs_ = clock_.nowNs();
        }
        due = *wallStartNs_ + static_cast<std::int64_t>(static_cast<double>(recordedNs - sessionStartNs_) / speed_);
    }
    clock_.sleepUntilNs(due);
}

Result<ReplayStream> ReplayStream::open(const SessionReader& session, StreamId stream, ReplayClock* clock) {
    VKFACE_ASSIGN(StreamReader reader, StreamReader::open(session, stream));
    std::string description =
        fmt::format("replay of {} ({}, recorded from {})", reader.header().value("stream", "?"),
                    session.folder().string(), session.source(stream).value_or("an unnamed source"));
    return ReplayStream(std::move(reader), clock, std::move(description));
}

Result<SourceEvent> ReplayStream::next(Record& record) {
    if (ended_) {
        return SourceEvent::End;
    }
    Result<bool> more = reader_.next(record);
    if (!more) {
        return std::move(more).error();
    }
    if (!*more) {
        ended_ = true;
        return SourceEvent::End;
    }
    if (clock_ != nullptr) {
        clock_->waitFor(record.timeNs);
    }
    if (record.type == RecordType::Gap) {
        ++stats_.gaps;
        return SourceEvent::Gap;
    }
    return SourceEvent::Frame;
}

Result<std::unique_ptr<ReplayFrameSource>> ReplayFrameSource::open(const SessionReader& session, StreamId stream,
                                                                   ReplayClock* clock) {
    VKFACE_CHECK(isVideo(stream));
    VKFACE_ASSIGN(ReplayStream replay, ReplayStream::open(session, stream, clock));
    const std::string codecName = replay.header().value("codec", "");
    const std::optional<VideoCodec> codec = parseVideoCodec(codecName);
    if (!codec) {
        return makeError(fmt::format("{} stream of {} uses codec '{}', which this vkface does not read",
                                     streamName(stream), session.folder().string(), codecName));
    }
    return std::unique_ptr<ReplayFrameSource>(new ReplayFrameSource(std::move(replay), *codec));
}

Result<SourceEvent> ReplayFrameSource::next(Frame& frame) {
    VKFACE_ASSIGN(SourceEvent event, stream_.next(record_));
    if (event == SourceEvent::Frame) {
        Result<void> decoded = decodeFrame(record_, codec_, frame);
        if (!decoded) {
            return std::move(decoded).error().context(stream_.describe());
        }
        dropped_ += frame.droppedBefore;
        stream_.countDelivered();
    }
    return event;
}

SourceStats ReplayFrameSource::stats() const {
    SourceStats s = stream_.stats();
    s.dropped = dropped_; // the losses the camera had while recording
    return s;
}

Result<std::unique_ptr<ReplayImuSource>> ReplayImuSource::open(const SessionReader& session, ReplayClock* clock) {
    VKFACE_ASSIGN(ReplayStream replay, ReplayStream::open(session, StreamId::Imu, clock));
    return std::unique_ptr<ReplayImuSource>(new ReplayImuSource(std::move(replay)));
}

Result<SourceEvent> ReplayImuSource::next(ImuSample& sample) {
    VKFACE_ASSIGN(SourceEvent event, stream_.next(record_));
    if (event == SourceEvent::Frame) {
        Result<ImuSample> decoded = decodeImu(record_);
        if (!decoded) {
            return std::move(decoded).error().context(stream_.describe());
        }
        sample = *decoded;
        stream_.countDelivered();
    }
    return event;
}

Result<std::unique_ptr<ReplayAudioSource>> ReplayAudioSource::open(const SessionReader& session, ReplayClock* clock) {
    VKFACE_ASSIGN(ReplayStream replay, ReplayStream::open(session, StreamId::Audio, clock));
    return std::unique_ptr<ReplayAudioSource>(new ReplayAudioSource(std::move(replay)));
}

Result<SourceEvent> ReplayAudioSource::next(AudioChunk& chunk) {
    VKFACE_ASSIGN(SourceEvent event, stream_.next(record_));
    if (event == SourceEvent::Frame) {
        Result<void> decoded = decodeAudio(record_, chunk);
        if (!decoded) {
            return std::move(decoded).error().context(stream_.describe());
        }
        stream_.countDelivered();
    }
    return event;
}

Result<std::unique_ptr<Replay>> openReplay(const std::filesystem::path& folder, ReplayOptions options) {
    VKFACE_ASSIGN(SessionReader session, SessionReader::open(folder));
    auto replay = std::make_unique<Replay>(Replay{std::move(session), nullptr, nullptr, nullptr, nullptr, nullptr});
    if (options.speed > 0) {
        replay->clock =
            std::make_unique<ReplayClock>(replay->session.manifest().value("startNs", std::int64_t{0}), options.speed,
                                          options.clock != nullptr ? *options.clock : monotonicClock());
    }
    const SessionReader& s = replay->session;
    if (s.has(StreamId::Mouth)) {
        VKFACE_ASSIGN(replay->mouth, ReplayFrameSource::open(s, StreamId::Mouth, replay->clock.get()));
    }
    if (s.has(StreamId::Eye)) {
        VKFACE_ASSIGN(replay->eye, ReplayFrameSource::open(s, StreamId::Eye, replay->clock.get()));
    }
    if (s.has(StreamId::Imu)) {
        VKFACE_ASSIGN(replay->imu, ReplayImuSource::open(s, replay->clock.get()));
    }
    if (s.has(StreamId::Audio)) {
        VKFACE_ASSIGN(replay->audio, ReplayAudioSource::open(s, replay->clock.get()));
    }
    return replay;
}

Result<std::vector<PromptCue>> readPrompts(const SessionReader& session) {
    std::vector<PromptCue> cues;
    if (!session.has(StreamId::Prompts)) {
        return cues;
    }
    VKFACE_ASSIGN(StreamReader reader, StreamReader::open(session, StreamId::Prompts));
    Record record;
    for (;;) {
        VKFACE_ASSIGN(bool more, reader.next(record));
        if (!more) {
            break;
        }
        if (record.type != RecordType::Data) {
            continue;
        }
        VKFACE_ASSIGN(nlohmann::json cue, decodePrompt(record));
        cues.push_back({record.timeNs, std::move(cue)});
    }
    return cues;
}

} // namespace vkface::capture
