// Records sources into a session folder (session.hpp): one capture thread per source, each writing its own
// stream, while the controlling thread shows the prompts and records them as cues. A failure anywhere (a
// full disk, a source that cannot go on) stops the whole recording cleanly: every thread ends, every file
// keeps what it had written, and the manifest says why it stopped.
#pragma once

#include "capture/session.hpp"
#include "capture/source.hpp"

#include <atomic>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace vkface::capture {

struct SessionSources {
    FrameSource* mouth = nullptr;
    FrameSource* eye = nullptr;
    ImuSource* imu = nullptr;
    AudioSource* audio = nullptr;
};

struct SessionRecorderOptions {
    SessionOptions session;
    bool prompts = true; // the session has a prompts stream (cue() may be called)
};

struct StreamProgress {
    std::uint64_t records = 0;
    SourceStats source;
};

struct RecordingSummary {
    std::string stopReason;
    std::array<std::optional<StreamProgress>, kAllStreams.size()> streams; // present streams only
};

class SessionRecorder {
public:
    // Creates the session and starts capturing. The sources must outlive the recorder and are used only by
    // its threads until stop() returns.
    static Result<std::unique_ptr<SessionRecorder>> start(const std::filesystem::path& folder, SessionSources sources,
                                                          SessionRecorderOptions options = {});
    ~SessionRecorder(); // stops, if stop() was not called

    // Records a prompt cue, stamped now. From the controlling thread.
    Result<void> cue(const nlohmann::json& cue);

    // True once the recording stopped by itself: a failure, or every source reached its end.
    bool stopped() const { return failed_.load() || running_.load() == 0; }
    // The failure that stopped it, if one did.
    std::optional<Error> failure() const;

    // Ends the threads and closes the session as complete with `reason` (or the failure's message). Returns
    // the summary, or the failure that stopped the recording (the session is closed either way).
    Result<RecordingSummary> stop(const std::string& reason);

    StreamProgress progress(StreamId stream) const;
    const std::filesystem::path& folder() const { return session_->folder(); }

private:
    SessionRecorder() = default;
    template <class Source, class Item, class Write>
    void run(StreamId stream, Source* source, Write write);
    void fail(Error error);

    std::unique_ptr<SessionWriter> session_;
    SessionSources sources_;
    std::vector<std::thread> threads_;
    std::atomic<bool> stopRequested_{false};
    std::atomic<bool> failed_{false};
    std::atomic<int> running_{0};
    std::array<std::atomic<std::uint64_t>, kAllStreams.size()> records_{};
    mutable std::mutex mutex_; // guards failure_ and stats_
    std::optional<Error> failure_;
    std::array<SourceStats, kAllStreams.size()> stats_{};
    bool stoppedCleanly_ = false;
};

} // namespace vkface::capture
