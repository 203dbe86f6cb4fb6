#include "capture/session_recorder.hpp"

#include "capture/clock.hpp"

#include <fmt/format.h>

namespace vkface::capture {

Result<std::unique_ptr<SessionRecorder>>
SessionRecorder::start(const std::filesystem::path& folder, SessionSources sources, SessionRecorderOptions options) {
    if (sources.mouth == nullptr && sources.eye == nullptr && sources.imu == nullptr && sources.audio == nullptr) {
        return makeError("nothing to record: no camera, IMU or microphone was given");
    }
    SessionLayout layout;
    if (sources.mouth != nullptr) {
        layout.with(StreamId::Mouth, sources.mouth->describe());
    }
    if (sources.eye != nullptr) {
        layout.with(StreamId::Eye, sources.eye->describe());
    }
    if (sources.imu != nullptr) {
        layout.with(StreamId::Imu, sources.imu->describe());
    }
    if (sources.audio != nullptr) {
        layout.with(StreamId::Audio, sources.audio->describe());
    }
    if (options.prompts) {
        layout.with(StreamId::Prompts, "the prompt script");
    }
    std::unique_ptr<SessionRecorder> recorder(new SessionRecorder());
    VKFACE_ASSIGN(recorder->session_, SessionWriter::create(folder, layout, options.session));
    recorder->sources_ = sources;
    SessionRecorder& r = *recorder;
    auto spawn = [&r](auto body) {
        r.running_.fetch_add(1);
        r.threads_.emplace_back(body);
    };
    if (sources.mouth != nullptr) {
        spawn([&r] {
            r.run<FrameSource, Frame>(StreamId::Mouth, r.sources_.mouth,
                                      [&r](const Frame& f) { return r.session_->writeFrame(StreamId::Mouth, f); });
        });
    }
    if (sources.eye != nullptr) {
        spawn([&r] {
            r.run<FrameSource, Frame>(StreamId::Eye, r.sources_.eye,
                                      [&r](const Frame& f) { return r.session_->writeFrame(StreamId::Eye, f); });
        });
    }
    if (sources.imu != nullptr) {
        spawn([&r] {
            r.run<ImuSource, ImuSample>(StreamId::Imu, r.sources_.imu,
                                        [&r](const ImuSample& s) { return r.session_->writeImu(s); });
        });
    }
    if (sources.audio != nullptr) {
        spawn([&r] {
            r.run<AudioSource, AudioChunk>(StreamId::Audio, r.sources_.audio,
                                           [&r](const AudioChunk& c) { return r.session_->writeAudio(c); });
        });
    }
    return recorder;
}

template <class Source, class Item, class Write>
void SessionRecorder::run(StreamId stream, Source* source, Write write) {
    Item item;
    const auto index = static_cast<std::size_t>(stream);
    auto publish = [&] {
        std::lock_guard lock(mutex_);
        stats_[index] = source->stats();
    };
    while (!stopRequested_.load() && !failed_.load()) {
        Result<SourceEvent> event = source->next(item);
        if (!event) {
            fail(std::move(event).error().context(fmt::format("recording the {} stream", streamName(stream))));
            break;
        }
        Result<void> written;
        if (*event == SourceEvent::Frame) {
            written = write(item);
        } else if (*event == SourceEvent::Gap) {
            written = session_->writeGap(stream, monotonicNs());
        } else if (*event == SourceEvent::End) {
            break;
        }
        if (!written) {
            fail(std::move(written).error());
            break;
        }
        if (*event != SourceEvent::Idle) {
            records_[index].fetch_add(1);
            publish();
        }
    }
    publish();
    running_.fetch_sub(1);
}

void SessionRecorder::fail(Error error) {
    std::lock_guard lock(mutex_);
    if (!failure_) {
        failure_ = std::move(error);
    }
    failed_.store(true);
}

std::optional<Error> SessionRecorder::failure() const {
    std::lock_guard lock(mutex_);
    return failure_;
}

Result<void> SessionRecorder::cue(const nlohmann::json& cue) {
    if (failed_.load()) {
        return *failure();
    }
    Result<void> written = session_->writePrompt(monotonicNs(), cue);
    if (!written) {
        fail(written.error());
        return written;
    }
    records_[static_cast<std::size_t>(StreamId::Prompts)].fetch_add(1);
    return {};
}

StreamProgress SessionRecorder::progress(StreamId stream) const {
    const auto index = static_cast<std::size_t>(stream);
    std::lock_guard lock(mutex_);
    return {records_[index].load(), stats_[index]};
}

Result<RecordingSummary> SessionRecorder::stop(const std::string& reason) {
    VKFACE_CHECK_MSG(!stoppedCleanly_, "SessionRecorder::stop called twice");
    stoppedCleanly_ = true;
    stopRequested_.store(true);
    for (std::thread& t : threads_) {
        t.join();
    }
    threads_.clear();
    const std::optional<Error> failed = failure();
    const std::string why = failed ? failed->message : reason;
    Result<void> finished = session_->finish(why);
    if (failed) {
        return *failed;
    }
    if (!finished) {
        return std::move(finished).error();
    }
    RecordingSummary summary;
    summary.stopReason = why;
    for (StreamId id : kAllStreams) {
        if (session_->has(id)) {
            summary.streams[static_cast<std::size_t>(id)] = progress(id);
        }
    }
    return summary;
}

SessionRecorder::~SessionRecorder() {
    if (!stoppedCleanly_) {
        Result<RecordingSummary> ignored = stop("the recorder was destroyed");
        static_cast<void>(ignored);
    }
}

} // namespace vkface::capture
