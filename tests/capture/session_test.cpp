#include "capture/audio.hpp"
#include "capture/camera_payloads.hpp"
#include "capture/clock.hpp"
#include "capture/replay.hpp"
#include "capture/scripted_v4l2.hpp"
#include "capture/session_recorder.hpp"
#include "capture/v4l2_camera.hpp"
#include "core/audio_file.hpp"
#include "tests/capture/fakes.hpp"

#include <algorithm>
#include <csignal>
#include <fstream>
#include <gtest/gtest.h>
#include <linux/videodev2.h>
#include <sndfile.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

namespace vkface::capture {
namespace {

using namespace testing;

bool waitUntil(const std::function<bool()>& done, double seconds) {
    const std::int64_t deadline = monotonicNs() + static_cast<std::int64_t>(seconds * 1e9);
    while (!done()) {
        if (monotonicNs() > deadline) {
            return false;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return true;
}

struct Recorded {
    std::vector<Frame> frames;
    std::vector<std::size_t> gapsAt; // positions in the event sequence
    std::optional<std::string> warning;
};

Recorded drain(ReplayFrameSource& source) {
    Recorded out;
    Frame frame;
    for (std::size_t position = 0;; ++position) {
        Result<SourceEvent> e = source.next(frame);
        EXPECT_TRUE(e.ok()) << (e.ok() ? "" : e.error().message);
        if (!e.ok() || *e == SourceEvent::End) {
            break;
        }
        if (*e == SourceEvent::Gap) {
            out.gapsAt.push_back(position);
        } else {
            out.frames.push_back(frame);
        }
    }
    out.warning = source.warning();
    return out;
}

TEST(Session, RecordsEveryStreamAndReplaysItExactly) {
    for (VideoCodec codec : {VideoCodec::Zstd, VideoCodec::Raw}) {
        SCOPED_TRACE(videoCodecName(codec));
        TempDir dir;
        const std::int64_t start = monotonicNs();
        SyntheticFrameSource mouth({64, 48, PixelFormat::Rgb8, 30, {10}, 33 * kNsPerMs}, start);
        SyntheticFrameSource eye({33, 25, PixelFormat::Gray8, 60, {}, 16 * kNsPerMs}, start);
        SyntheticImuSource imu(500, start);
        SyntheticAudioSource audio(50, 20, start);
        SessionRecorderOptions options;
        options.session.codec = codec;
        Result<std::unique_ptr<SessionRecorder>> recorder =
            SessionRecorder::start(dir / "session", {&mouth, &eye, &imu, &audio}, options);
        ASSERT_TRUE(recorder.ok()) << recorder.error().message;
        ASSERT_TRUE(
            (*recorder)->cue({{"kind", "sentence"}, {"name", "The birch canoe slid on the smooth planks."}}).ok());
        ASSERT_TRUE((*recorder)->cue({{"kind", "expression"}, {"name", "cheekPuff"}}).ok());
        ASSERT_TRUE(waitUntil([&] { return (*recorder)->stopped(); }, 30));
        Result<RecordingSummary> summary = (*recorder)->stop("the script ended");
        ASSERT_TRUE(summary.ok()) << summary.error().message;
        EXPECT_EQ(summary->stopReason, "the script ended");
        EXPECT_EQ(summary->streams[static_cast<std::size_t>(StreamId::Mouth)]->records, 30u); // 29 frames, 1 gap
        EXPECT_EQ(summary->streams[static_cast<std::size_t>(StreamId::Imu)]->records, 500u);

        Result<std::unique_ptr<Replay>> replay = openReplay(dir / "session", {.speed = 0});
        ASSERT_TRUE(replay.ok()) << replay.error().message;
        EXPECT_TRUE((*replay)->session.complete());
        EXPECT_EQ((*replay)->session.manifest()["stopReason"], "the script ended");
        EXPECT_EQ((*replay)->session.source(StreamId::Mouth), "synthetic video");

        const Recorded m = drain(*(*replay)->mouth);
        ASSERT_EQ(m.frames.size(), 29u);
        EXPECT_EQ(m.gapsAt, (std::vector<std::size_t>{10}));
        EXPECT_FALSE(m.warning);
        for (const Frame& f : m.frames) {
            EXPECT_TRUE(isSyntheticFrame(f)) << "frame " << f.sequence;
            EXPECT_EQ(f.timeNs, start + static_cast<std::int64_t>(f.sequence) * 33 * kNsPerMs);
            EXPECT_EQ(f.droppedBefore, f.sequence % 3 == 2 ? 1u : 0u);
            EXPECT_EQ(f.format, PixelFormat::Rgb8);
        }
        const Recorded e = drain(*(*replay)->eye);
        ASSERT_EQ(e.frames.size(), 60u);
        EXPECT_TRUE(isSyntheticFrame(e.frames[59]));
        EXPECT_EQ(e.frames[59].width, 33u);
        EXPECT_EQ(e.frames[59].format, PixelFormat::Gray8);
        EXPECT_EQ((*replay)->mouth->stats().dropped, 10u); // the camera's own losses, as recorded

        ImuSample sample;
        for (std::uint64_t i = 0; i < 500; ++i) {
            ASSERT_EQ((*replay)->imu->next(sample).value(), SourceEvent::Frame);
            const ImuSample want = SyntheticImuSource::expected(i, start);
            EXPECT_EQ(sample.timeNs, want.timeNs);
            EXPECT_EQ(sample.gyro, want.gyro);
            EXPECT_EQ(sample.accel, want.accel);
        }
        EXPECT_EQ((*replay)->imu->next(sample).value(), SourceEvent::End);

        Result<AudioTrack> track = readAudioTrack((*replay)->session);
        ASSERT_TRUE(track.ok()) << track.error().message;
        EXPECT_EQ(track->sampleRate, 48000u);
        EXPECT_EQ(track->startNs, start);
        ASSERT_EQ(track->frames(), 50u * 480); // the lost chunk is silence, so time stays aligned
        EXPECT_EQ(track->silenceFrames, 480u);
        for (std::size_t i = 0; i < track->frames(); i += 97) {
            const bool lost = i >= 20 * 480 && i < 21 * 480;
            ASSERT_EQ(track->samples[i], lost ? 0 : SyntheticAudioSource::sample(i)) << i;
        }

        Result<std::vector<PromptCue>> cues = readPrompts((*replay)->session);
        ASSERT_TRUE(cues.ok());
        ASSERT_EQ(cues->size(), 2u);
        EXPECT_EQ((*cues)[1].cue["name"], "cheekPuff");
        EXPECT_GE((*cues)[0].timeNs, start);
    }
}

TEST(Session, AFullDiskStopsTheRecordingCleanlyAndKeepsWhatWasWritten) {
    TempDir dir;
    FullDisk disk(400'000);
    SyntheticFrameSource mouth({64, 48, PixelFormat::Rgb8, std::nullopt, {}, 0});
    SyntheticImuSource imu(1'000'000);
    SessionRecorderOptions options;
    options.session.io = &disk;
    options.session.codec = VideoCodec::Raw;
    Result<std::unique_ptr<SessionRecorder>> recorder =
        SessionRecorder::start(dir / "session", {&mouth, nullptr, &imu}, options);
    ASSERT_TRUE(recorder.ok());
    ASSERT_TRUE(waitUntil([&] { return (*recorder)->stopped(); }, 30)) << "the recording did not stop";
    ASSERT_TRUE((*recorder)->failure());
    Result<RecordingSummary> stopped = (*recorder)->stop("not reached");
    ASSERT_FALSE(stopped.ok());
    EXPECT_NE(stopped.error().message.find("disk is full"), std::string::npos) << stopped.error().message;
    EXPECT_NE(stopped.error().message.find("free some space"), std::string::npos);

    Result<std::unique_ptr<Replay>> replay = openReplay(dir / "session", {.speed = 0});
    ASSERT_TRUE(replay.ok()) << replay.error().message;
    EXPECT_NE((*replay)->session.manifest()["stopReason"].get<std::string>().find("disk is full"), std::string::npos);
    const Recorded m = drain(*(*replay)->mouth);
    EXPECT_GT(m.frames.size(), 0u);
    EXPECT_EQ(m.frames.size(), (*replay)->session.expectedRecords(StreamId::Mouth));
    for (std::size_t i = 0; i < m.frames.size(); ++i) {
        EXPECT_EQ(m.frames[i].sequence, i);
        EXPECT_TRUE(isSyntheticFrame(m.frames[i]));
    }
    EXPECT_FALSE(m.warning);
}

TEST(Session, ARecordingKilledMidWriteReplaysEveryCompleteFrame) {
    TempDir dir;
    const auto folder = dir / "session";
    constexpr std::uint32_t kWidth = 320;
    constexpr std::uint32_t kHeight = 240;
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
        SyntheticFrameSource mouth({kWidth, kHeight, PixelFormat::Rgb8, std::nullopt, {}, 0});
        SyntheticImuSource imu(100'000'000);
        SessionRecorderOptions options;
        options.session.codec = VideoCodec::Raw; // big records: a kill is likely to land inside one
        Result<std::unique_ptr<SessionRecorder>> recorder =
            SessionRecorder::start(folder, {&mouth, nullptr, &imu}, options);
        if (!recorder.ok()) {
            _exit(2);
        }
        for (;;) {
            pause();
        }
    }
    const auto mouthFile = folder / "mouth.vkrec";
    const bool grew = waitUntil(
        [&] {
            std::error_code ec;
            return std::filesystem::file_size(mouthFile, ec) > 8'000'000 && !ec;
        },
        60);
    kill(child, SIGKILL);
    int status = 0;
    ASSERT_EQ(waitpid(child, &status, 0), child);
    ASSERT_TRUE(grew) << "the child recorded too little";
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);

    Result<std::unique_ptr<Replay>> replay = openReplay(folder, {.speed = 0});
    ASSERT_TRUE(replay.ok()) << replay.error().message;
    EXPECT_FALSE((*replay)->session.complete());
    const Recorded m = drain(*(*replay)->mouth);
    ASSERT_GT(m.frames.size(), 10u);
    for (std::size_t i = 0; i < m.frames.size(); ++i) {
        ASSERT_EQ(m.frames[i].sequence, i);
        ASSERT_TRUE(isSyntheticFrame(m.frames[i])) << "frame " << i;
    }
    // Every complete frame came back: what is left after them is less than one frame record.
    Result<RecordReader> reader = RecordReader::open(mouthFile);
    ASSERT_TRUE(reader.ok());
    const std::uint64_t recordBytes = 24 + 24 + std::uint64_t{kWidth} * kHeight * 3;
    const std::uint64_t headerBytes = 20 + reader->header().dump().size();
    const std::uint64_t size = std::filesystem::file_size(mouthFile);
    EXPECT_LT(size - headerBytes - m.frames.size() * recordBytes, recordBytes);
    EXPECT_EQ(m.warning.has_value(), (size - headerBytes) % recordBytes != 0);

    ImuSample sample;
    std::uint64_t samples = 0;
    while ((*replay)->imu->next(sample).value() == SourceEvent::Frame) {
        EXPECT_EQ(sample.gyro, SyntheticImuSource::expected(samples, 0).gyro);
        ++samples;
    }
    EXPECT_GT(samples, 0u);
}

TEST(Session, ACameraUnpluggedWhileRecordingLeavesAGapAndRecordingGoesOn) {
    TempDir dir;
    ScriptedV4l2 v4l2;
    ScriptedCamera c;
    c.formats = {{V4L2_PIX_FMT_MJPEG, "MJPG", true, {{160, 120, {30}}}}};
    c.payload = testPatternPayload();
    c.faults = {{8, ScriptedFault::Unplug}};
    v4l2.add(c);
    CameraOptions options;
    options.device = "/dev/video0";
    options.request = {160, 120, 30, PixelFormat::Rgb8};
    options.waitMs = 20;
    options.reconnect = {1'000'000, 4'000'000};
    Result<std::unique_ptr<V4l2Camera>> camera = V4l2Camera::open(v4l2, options);
    ASSERT_TRUE(camera.ok());
    Result<std::unique_ptr<SessionRecorder>> recorder =
        SessionRecorder::start(dir / "s", {camera->get()}, {.prompts = false});
    ASSERT_TRUE(recorder.ok());
    SessionRecorder& r = **recorder;
    ASSERT_TRUE(waitUntil([&] { return r.progress(StreamId::Mouth).source.gaps == 1; }, 30));
    std::this_thread::sleep_for(std::chrono::milliseconds(50)); // away for a while
    v4l2.replug("/dev/video0", "/dev/video1");
    ASSERT_TRUE(waitUntil([&] { return r.progress(StreamId::Mouth).records >= 20; }, 30));
    Result<RecordingSummary> summary = r.stop("done");
    ASSERT_TRUE(summary.ok()) << summary.error().message;
    EXPECT_EQ(summary->streams[0]->source.reconnects, 1u);

    Result<std::unique_ptr<Replay>> replay = openReplay(dir / "s", {.speed = 0});
    ASSERT_TRUE(replay.ok());
    const Recorded m = drain(*(*replay)->mouth);
    ASSERT_GE(m.frames.size(), 19u);
    EXPECT_EQ(m.gapsAt, (std::vector<std::size_t>{8}));
    for (std::size_t i = 0; i < m.frames.size(); ++i) {
        EXPECT_EQ(m.frames[i].sequence, i); // the camera's frames 0-7, then 8 on after the replug
    }
}

TEST(Session, ASourceThatFailsStopsTheRecordingWithItsReason) {
    class Failing final : public FrameSource {
    public:
        Result<SourceEvent> next(Frame& frame) override {
            if (++calls_ > 3) {
                return makeError("the camera's firmware crashed");
            }
            frame.reshape(8, 8, PixelFormat::Gray8);
            frame.timeNs = calls_;
            return SourceEvent::Frame;
        }
        std::string describe() const override { return "failing"; }
        SourceStats stats() const override { return {}; }

    private:
        int calls_ = 0;
    };
    TempDir dir;
    Failing failing;
    SyntheticImuSource imu(100'000'000);
    Result<std::unique_ptr<SessionRecorder>> recorder =
        SessionRecorder::start(dir / "s", {&failing, nullptr, &imu}, {});
    ASSERT_TRUE(recorder.ok());
    ASSERT_TRUE(waitUntil([&] { return (*recorder)->stopped(); }, 30));
    Result<RecordingSummary> stopped = (*recorder)->stop("not reached");
    ASSERT_FALSE(stopped.ok());
    EXPECT_NE(stopped.error().message.find("recording the mouth stream: the camera's firmware crashed"),
              std::string::npos)
        << stopped.error().message;
    Result<std::unique_ptr<Replay>> replay = openReplay(dir / "s", {.speed = 0});
    ASSERT_TRUE(replay.ok());
    EXPECT_EQ(drain(*(*replay)->mouth).frames.size(), 3u);
}

TEST(Session, ATruncatedFileOfAFinishedSessionIsAnError) {
    TempDir dir;
    SyntheticFrameSource mouth({16, 16, PixelFormat::Rgb8, 10, {}, kNsPerMs});
    Result<std::unique_ptr<SessionRecorder>> recorder = SessionRecorder::start(dir / "s", {&mouth}, {.prompts = false});
    ASSERT_TRUE(recorder.ok());
    ASSERT_TRUE(waitUntil([&] { return (*recorder)->stopped(); }, 30));
    ASSERT_TRUE((*recorder)->stop("done").ok());
    const auto file = dir / "s" / "mouth.vkrec";
    const std::uint64_t size = std::filesystem::file_size(file);
    for (std::uint64_t cut : {std::uint64_t{24 + 24 + 16 * 16 * 3}, std::uint64_t{100}}) {
        SCOPED_TRACE(cut);
        const auto copy = dir / ("copy" + std::to_string(cut));
        std::filesystem::copy(dir / "s", copy, std::filesystem::copy_options::recursive);
        std::filesystem::resize_file(copy / "mouth.vkrec", size - cut);
        Result<std::unique_ptr<Replay>> replay = openReplay(copy, {.speed = 0});
        ASSERT_TRUE(replay.ok());
        Frame frame;
        Result<SourceEvent> e = SourceEvent::Frame;
        while (e.ok() && *e != SourceEvent::End) {
            e = (*replay)->mouth->next(frame);
        }
        ASSERT_FALSE(e.ok());
        EXPECT_NE(e.error().message.find("truncated"), std::string::npos) << e.error().message;
    }
}

TEST(Session, RefusesFoldersItShouldNotTouch) {
    TempDir dir;
    std::ofstream(dir / "notes.txt") << "keep me\n";
    Result<std::unique_ptr<SessionWriter>> over =
        SessionWriter::create(dir.path(), SessionLayout().with(StreamId::Imu, "x"));
    ASSERT_FALSE(over.ok());
    EXPECT_NE(over.error().message.find("not an empty folder"), std::string::npos);
    EXPECT_TRUE(std::filesystem::exists(dir / "notes.txt"));
    Result<SessionReader> notSession = SessionReader::open(dir.path());
    ASSERT_FALSE(notSession.ok());
    EXPECT_NE(notSession.error().message.find("not a vkface session"), std::string::npos);
    std::ofstream(dir / "manifest.json") << "{ not json";
    EXPECT_NE(SessionReader::open(dir.path()).error().message.find("not valid JSON"), std::string::npos);
}

// Fields of the wrong type, in the manifest or in a stream's header, are a damaged session, not an exception.
TEST(Session, FieldsOfTheWrongTypeAreADamagedSession) {
    TempDir dir;
    for (const char* manifest : {R"({"format": 5, "version": 1, "streams": {}})",
                                 R"({"format": "vkface-session", "version": "1", "streams": {}})",
                                 R"({"format": "vkface-session", "version": 1, "complete": "yes", "streams": {}})",
                                 R"({"format": "vkface-session", "version": 1, "streams": {"imu": 7}})",
                                 R"({"format": "vkface-session", "version": 1, "streams": {"imu": {"file": 3}}})"}) {
        std::ofstream(dir / "manifest.json", std::ios::trunc) << manifest;
        Result<std::unique_ptr<Replay>> r = openReplay(dir.path(), {.speed = 0});
        ASSERT_FALSE(r.ok()) << manifest;
        EXPECT_NE(r.error().message.find("manifest.json"), std::string::npos) << r.error().message;
    }
}

// A clock the test owns: it reads a set time, and a sleep records its deadline and moves the time there at once.
class FakeClock final : public Clock {
public:
    explicit FakeClock(std::int64_t nowNs)
        : now_(nowNs) {}
    std::int64_t nowNs() override { return now_; }
    void sleepUntilNs(std::int64_t deadlineNs) override {
        deadlines.push_back(deadlineNs);
        now_ = std::max(now_, deadlineNs);
    }
    std::vector<std::int64_t> deadlines;

private:
    std::int64_t now_;
};

TEST(Replay, KeepsTheRecordedTimingOrRunsAsFastAsAsked) {
    TempDir dir;
    // Written directly, so every record's offset from the session's start is known exactly: mouth frames
    // 20 ms apart from 5 ms on (a gap in the place of the fourth), and two IMU samples between them.
    Result<std::unique_ptr<SessionWriter>> writer = SessionWriter::create(
        dir / "s", SessionLayout().with(StreamId::Mouth, "synthetic video").with(StreamId::Imu, "synthetic IMU"));
    ASSERT_TRUE(writer.ok()) << writer.error().message;
    const std::int64_t sessionStart = SessionReader::open(dir / "s")->manifest()["startNs"].get<std::int64_t>();
    const std::vector<std::int64_t> mouthMs{5, 25, 45, 65, 85};
    const std::vector<std::int64_t> imuMs{10, 30};
    for (std::size_t k = 0; k < mouthMs.size(); ++k) {
        const std::int64_t t = sessionStart + mouthMs[k] * kNsPerMs;
        if (k == 3) {
            ASSERT_TRUE((*writer)->writeGap(StreamId::Mouth, t).ok());
            continue;
        }
        Frame frame;
        frame.reshape(8, 8, PixelFormat::Gray8);
        frame.sequence = k;
        frame.timeNs = t;
        ASSERT_TRUE((*writer)->writeFrame(StreamId::Mouth, frame).ok());
    }
    for (std::int64_t ms : imuMs) {
        ASSERT_TRUE((*writer)->writeImu({.timeNs = sessionStart + ms * kNsPerMs}).ok());
    }
    ASSERT_TRUE((*writer)->finish("done").ok());

    constexpr std::int64_t kWallStart = 7'000'000'000'000; // far from the session's times, so never mixed up
    struct Speed {
        std::int64_t times; // speed = times / per: faster, slower, as recorded, or 0: as fast as possible
        std::int64_t per;
    };
    for (Speed speedRatio : {Speed{1, 1}, Speed{2, 1}, Speed{1, 2}, Speed{0, 1}}) {
        const double speed = static_cast<double>(speedRatio.times) / static_cast<double>(speedRatio.per);
        SCOPED_TRACE(speed);
        FakeClock clock(kWallStart);
        Result<std::unique_ptr<Replay>> replay = openReplay(dir / "s", {.speed = speed, .clock = &clock});
        ASSERT_TRUE(replay.ok()) << replay.error().message;
        Frame frame;
        std::vector<std::int64_t> recorded;
        Result<SourceEvent> event = SourceEvent::Frame;
        while ((event = (*replay)->mouth->next(frame)).ok() && *event != SourceEvent::End) {
            if (*event == SourceEvent::Frame) {
                recorded.push_back(frame.timeNs - sessionStart);
            }
        }
        ASSERT_TRUE(event.ok()) << event.error().message;
        EXPECT_EQ(recorded, (std::vector<std::int64_t>{5 * kNsPerMs, 25 * kNsPerMs, 45 * kNsPerMs, 85 * kNsPerMs}))
            << "the frames keep their recorded times";
        ImuSample sample;
        while ((*replay)->imu->next(sample).value() == SourceEvent::Frame) {
        }
        if (speed == 0) {
            EXPECT_TRUE(clock.deadlines.empty()) << "as fast as possible waits for nothing";
            continue;
        }
        // Each record, the gap included, is due (its time - the session's start) / speed after the first was
        // asked for; the IMU stream runs on the same clock.
        std::vector<std::int64_t> due;
        for (const std::vector<std::int64_t>* stream : {&mouthMs, &imuMs}) {
            for (std::int64_t ms : *stream) {
                due.push_back(kWallStart + ms * kNsPerMs * speedRatio.per / speedRatio.times);
            }
        }
        EXPECT_EQ(clock.deadlines, due);
    }
}

TEST(Audio, ExportsAWavFileOfTheTrack) {
    TempDir dir;
    AudioTrack track;
    track.sampleRate = 48000;
    track.channels = 1;
    for (std::uint64_t i = 0; i < 4800; ++i) {
        track.samples.push_back(SyntheticAudioSource::sample(i));
    }
    ASSERT_TRUE(
        writeWav(dir / "a.wav", track.samples, {.sampleRate = track.sampleRate, .channels = track.channels}).ok());
    SF_INFO info{};
    SNDFILE* file = sf_open((dir / "a.wav").c_str(), SFM_READ, &info);
    ASSERT_NE(file, nullptr);
    EXPECT_EQ(info.samplerate, 48000);
    EXPECT_EQ(info.frames, 4800);
    std::vector<std::int16_t> back(4800);
    EXPECT_EQ(sf_readf_short(file, back.data(), 4800), 4800);
    sf_close(file);
    EXPECT_EQ(back, track.samples);
}

TEST(Audio, SaysWhenThereIsNoMicrophone) {
    Result<std::unique_ptr<AlsaAudio>> audio = AlsaAudio::open({.device = "hw:CARD=vkfaceNoSuchCard"});
    ASSERT_FALSE(audio.ok());
    EXPECT_NE(audio.error().message.find("cannot open the microphone"), std::string::npos) << audio.error().message;
    EXPECT_NE(audio.error().message.find("--audio none"), std::string::npos);
}

} // namespace
} // namespace vkface::capture
