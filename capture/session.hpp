// A recorded session: one folder holding
//
//   manifest.json   what the session holds; rewritten (atomically) when the recording stops cleanly,
//                   with "complete": true, why it stopped and each stream's record count
//   mouth.vkrec     mouth camera frames, lossless (raw pixels, or zstd-compressed pixels)
//   eye.vkrec       eye camera frames, likewise
//   imu.vkrec       IMU samples (gyro rad/s, accel m/s², float32)
//   audio.vkrec     audio chunks (signed 16-bit PCM, 48 kHz from the microphone)
//   prompts.vkrec   the cues shown to the subject (JSON), timed on the same clock
//
// Every stream is a record file (record_file.hpp) whose records carry session-clock timestamps, so one
// timestamp per frame on one clock comes with the format. A stream that lost its device holds a gap record
// there. A session cut off by a crash or SIGKILL has "complete": false and replays up to each stream's last
// whole record; in a complete session, a stream with fewer records than the manifest lists was truncated
// afterwards, which is an error.
//
// Why not a video container: a Matroska/FFV1 file written through OpenCV's FFmpeg backend (which Debian's
// OpenCV has) cannot say which frame a killed writer completed last, and OpenCV does not expose its
// timestamps; the record files make both part of the format.
#pragma once

#include "capture/record_file.hpp"
#include "capture/source.hpp"

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace vkface::capture {

enum class StreamId { Mouth, Eye, Imu, Audio, Prompts };
constexpr std::array<StreamId, 5> kAllStreams = {StreamId::Mouth, StreamId::Eye, StreamId::Imu, StreamId::Audio,
                                                 StreamId::Prompts};
const char* streamName(StreamId stream); // "mouth", ... (the file is <name>.vkrec)
bool isVideo(StreamId stream);

enum class VideoCodec { Raw, Zstd };
const char* videoCodecName(VideoCodec codec);
std::optional<VideoCodec> parseVideoCodec(std::string_view name);

struct SessionOptions {
    VideoCodec codec = VideoCodec::Zstd;
    int zstdLevel = 1; // fast: a 640×480 frame compresses in a few milliseconds on one core
    RecordWriterOptions writer;
    FileIo* io = nullptr; // default: systemFileIo()
};

// What a writer was asked to record: for each stream present, a description of its source.
struct SessionLayout {
    std::array<std::optional<std::string>, kAllStreams.size()> sources;
    SessionLayout& with(StreamId stream, std::string source) {
        sources[static_cast<std::size_t>(stream)] = std::move(source);
        return *this;
    }
};

struct StreamSummary {
    std::uint64_t records = 0;
    std::uint64_t bytes = 0;
};

// Writes a session. Each stream's write calls may come from a thread of their own (one thread per stream);
// finish() must come after all of them.
class SessionWriter {
public:
    // Creates `folder` (it must not exist, or be empty) and the files of the streams in `layout`.
    static Result<std::unique_ptr<SessionWriter>> create(const std::filesystem::path& folder, SessionLayout layout,
                                                         SessionOptions options = {});
    ~SessionWriter();

    Result<void> writeFrame(StreamId stream, const Frame& frame);
    Result<void> writeImu(const ImuSample& sample);
    Result<void> writeAudio(const AudioChunk& chunk);
    Result<void> writePrompt(std::int64_t timeNs, const nlohmann::json& cue);
    // Records that `stream` lost its device at timeNs.
    Result<void> writeGap(StreamId stream, std::int64_t timeNs);

    // Closes every stream and rewrites the manifest as complete, with `stopReason`. Returns the first write
    // error any stream met (the files then still hold everything before it).
    Result<void> finish(const std::string& stopReason);

    bool has(StreamId stream) const { return streams_[static_cast<std::size_t>(stream)] != nullptr; }
    StreamSummary summary(StreamId stream) const;
    const std::filesystem::path& folder() const { return folder_; }

private:
    struct Stream;
    SessionWriter() = default;
    Result<void> writeManifest(bool complete, const std::string& stopReason);
    Stream& stream(StreamId id);

    std::filesystem::path folder_;
    SessionLayout layout_;
    SessionOptions options_;
    nlohmann::json manifest_;
    std::array<std::unique_ptr<Stream>, kAllStreams.size()> streams_;
    bool finished_ = false;
};

// Reads a session folder.
class SessionReader {
public:
    static Result<SessionReader> open(const std::filesystem::path& folder);

    const nlohmann::json& manifest() const { return manifest_; }
    bool complete() const; // the recording stopped cleanly
    bool has(StreamId stream) const;
    std::optional<std::string> source(StreamId stream) const;
    // The record count the manifest of a complete session lists for the stream.
    std::optional<std::uint64_t> expectedRecords(StreamId stream) const;
    std::filesystem::path file(StreamId stream) const;
    const std::filesystem::path& folder() const { return folder_; }

private:
    std::filesystem::path folder_;
    nlohmann::json manifest_;
};

// Reads one stream of a session, record by record, checking it against the manifest: a torn tail ends an
// incomplete session's stream with a warning; in a complete session, missing records are an error.
class StreamReader {
public:
    static Result<StreamReader> open(const SessionReader& session, StreamId stream);
    StreamId id() const { return id_; }
    const nlohmann::json& header() const { return reader_.header(); } // the file's stream description
    // The next record: true, or false at the end of the stream.
    Result<bool> next(Record& record);
    const std::optional<std::string>& warning() const { return reader_.tornTail(); }
    std::uint64_t records() const { return reader_.records(); }

private:
    StreamReader(StreamId id, RecordReader reader, std::optional<std::uint64_t> expected)
        : id_(id)
        , reader_(std::move(reader))
        , expected_(expected) {}

    StreamId id_;
    RecordReader reader_;
    std::optional<std::uint64_t> expected_;
};

// The fixed start of a frame record's payload; the pixels follow, rows packed, raw or zstd-compressed.
struct FrameRecordPrefix {
    std::uint64_t sequence;
    std::uint32_t droppedBefore;
    std::uint32_t width;
    std::uint32_t height;
    std::uint32_t format; // a PixelFormat
};
static_assert(sizeof(FrameRecordPrefix) == 24);

// Payload codecs of the streams.
Result<void> decodeFrame(const Record& record, VideoCodec codec, Frame& frame);
Result<ImuSample> decodeImu(const Record& record);
Result<void> decodeAudio(const Record& record, AudioChunk& chunk);
Result<nlohmann::json> decodePrompt(const Record& record);

} // namespace vkface::capture
