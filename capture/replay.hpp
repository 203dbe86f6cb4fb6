// A recorded session as sources: its camera streams as FrameSources, its IMU as an ImuSource, its audio as
// an AudioSource, at the recorded timing (optionally faster or slower) or as fast as they are read.
// Frames keep their recorded timestamps; gaps in the recording come back as SourceEvent::Gap; the end of a
// stream is SourceEvent::End. A stream cut off by a crash ends at its last whole record, with a warning.
#pragma once

#include "capture/clock.hpp"
#include "capture/session.hpp"
#include "capture/source.hpp"

#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace vkface::capture {

// Keeps the streams of one replay in step: an item recorded at t is released at
// wallStart + (t - sessionStart) / speed on `clock`, where wallStart is when the first item was asked for.
// Thread-safe (the sources of a session may run on different threads) if `clock` is.
class ReplayClock {
public:
    // `clock` must outlive the replay clock.
    ReplayClock(std::int64_t sessionStartNs, double speed, Clock& clock = monotonicClock());
    void waitFor(std::int64_t recordedNs);

private:
    std::mutex mutex_;
    std::int64_t sessionStartNs_;
    double speed_;
    Clock& clock_;
    std::optional<std::int64_t> wallStartNs_;
};

// One stream of a session, decoded; the common part of the replay sources.
class ReplayStream {
public:
    static Result<ReplayStream> open(const SessionReader& session, StreamId stream, ReplayClock* clock);
    // The next record: Frame (data in `record`), Gap or End.
    Result<SourceEvent> next(Record& record);
    const std::optional<std::string>& warning() const { return reader_.warning(); }
    const nlohmann::json& header() const { return reader_.header(); }
    std::string describe() const { return description_; }
    SourceStats stats() const { return stats_; }
    void countDelivered() { ++stats_.delivered; }

private:
    ReplayStream(StreamReader reader, ReplayClock* clock, std::string description)
        : reader_(std::move(reader))
        , clock_(clock)
        , description_(std::move(description)) {}

    StreamReader reader_;
    ReplayClock* clock_;
    std::string description_;
    SourceStats stats_;
    bool ended_ = false;
};

class ReplayFrameSource final : public FrameSource {
public:
    // `clock` null: as fast as possible. The clock must outlive the source.
    static Result<std::unique_ptr<ReplayFrameSource>> open(const SessionReader& session, StreamId stream,
                                                           ReplayClock* clock);
    Result<SourceEvent> next(Frame& frame) override;
    std::string describe() const override { return stream_.describe(); }
    SourceStats stats() const override;
    const std::optional<std::string>& warning() const { return stream_.warning(); }

private:
    ReplayFrameSource(ReplayStream stream, VideoCodec codec)
        : stream_(std::move(stream))
        , codec_(codec) {}
    ReplayStream stream_;
    VideoCodec codec_;
    Record record_;
    std::uint64_t dropped_ = 0;
};

class ReplayImuSource final : public ImuSource {
public:
    static Result<std::unique_ptr<ReplayImuSource>> open(const SessionReader& session, ReplayClock* clock);
    Result<SourceEvent> next(ImuSample& sample) override;
    std::string describe() const override { return stream_.describe(); }
    SourceStats stats() const override { return stream_.stats(); }
    const std::optional<std::string>& warning() const { return stream_.warning(); }

private:
    explicit ReplayImuSource(ReplayStream stream)
        : stream_(std::move(stream)) {}
    ReplayStream stream_;
    Record record_;
};

class ReplayAudioSource final : public AudioSource {
public:
    static Result<std::unique_ptr<ReplayAudioSource>> open(const SessionReader& session, ReplayClock* clock);
    Result<SourceEvent> next(AudioChunk& chunk) override;
    std::string describe() const override { return stream_.describe(); }
    SourceStats stats() const override { return stream_.stats(); }
    const std::optional<std::string>& warning() const { return stream_.warning(); }

private:
    explicit ReplayAudioSource(ReplayStream stream)
        : stream_(std::move(stream)) {}
    ReplayStream stream_;
    Record record_;
};

struct ReplayOptions {
    double speed = 1;       // 0: as fast as possible
    Clock* clock = nullptr; // what the replay is paced by; null: monotonicClock()
};

// Every stream of a session, opened for replay on one clock. Streams the session lacks stay null.
struct Replay {
    SessionReader session;
    std::unique_ptr<ReplayClock> clock;
    std::unique_ptr<ReplayFrameSource> mouth;
    std::unique_ptr<ReplayFrameSource> eye;
    std::unique_ptr<ReplayImuSource> imu;
    std::unique_ptr<ReplayAudioSource> audio;
};
Result<std::unique_ptr<Replay>> openReplay(const std::filesystem::path& folder, ReplayOptions options = {});

struct PromptCue {
    std::int64_t timeNs = 0;
    nlohmann::json cue;
};
// The cues shown during a session, in order.
Result<std::vector<PromptCue>> readPrompts(const SessionReader& session);

} // namespace vkface::capture
