// `vkface replay`: plays a recorded session back through the same sources the live pipeline uses, at its
// recorded timing or as fast as possible, checking every record, and reports what it holds. Optionally
// exports the frames as PNG images and the audio as a WAV file.
#include "capture/replay.hpp"
#include "capture/audio.hpp"
#include "capture/frame_image.hpp"
#include "core/audio_file.hpp"
#include "tools/commands.hpp"
#include "tools/lib/progress.hpp"
#include "tools/options.hpp"

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fmt/format.h>
#include <mutex>
#include <thread>

namespace vkface::tools {

namespace {

struct ReplayOptions {
    std::string session;
    double speed = 1;
    bool fast = false;
    std::string exportFrames;
    std::string exportAudio;
};

struct StreamReport {
    std::uint64_t items = 0;
    std::uint64_t gaps = 0;
    std::int64_t firstNs = 0;
    std::int64_t lastNs = 0;
    std::optional<std::string> warning;
    std::optional<Error> error;
    std::string extra;
};

template <class Source, class Item, class OnItem>
StreamReport play(Source& source, OnItem onItem) {
    StreamReport report;
    Item item;
    for (;;) {
        Result<capture::SourceEvent> event = source.next(item);
        if (!event) {
            report.error = std::move(event).error();
            break;
        }
        if (*event == capture::SourceEvent::End) {
            break;
        }
        if (*event == capture::SourceEvent::Gap) {
            ++report.gaps;
            continue;
        }
        if (report.items == 0) {
            report.firstNs = item.timeNs;
        }
        report.lastNs = item.timeNs;
        ++report.items;
        if (Result<void> handled = onItem(item); !handled) {
            report.error = handled.error();
            break;
        }
    }
    report.warning = source.warning();
    return report;
}

void printReport(const char* name, const char* unit, const StreamReport& r) {
    const double seconds = static_cast<double>(r.lastNs - r.firstNs) * 1e-9;
    fmt::print("  {:7} {} {}, {} gaps, {:.2f} s", name, r.items, unit, r.gaps, seconds);
    if (r.items > 1 && seconds > 0) {
        fmt::print(", {:.1f} per second", static_cast<double>(r.items - 1) / seconds);
    }
    fmt::print("{}\n", r.extra);
    if (r.warning) {
        fmt::print("         warning: {}\n", *r.warning);
    }
}

void replay(const ReplayOptions& o) {
    Result<std::unique_ptr<capture::Replay>> opened = capture::openReplay(o.session, {.speed = o.fast ? 0 : o.speed});
    if (!opened) {
        fail(opened.error().message);
        return;
    }
    capture::Replay& r = **opened;
    const nlohmann::json& m = r.session.manifest();
    fmt::print("session {} (recorded {}): {}\n", o.session, m.value("created", "?"),
               r.session.complete() ? "complete, stopped because: " + m.value("stopReason", "?")
                                    : std::string("interrupted (not stopped cleanly); replaying up to the last "
                                                  "whole record of each stream"));
    for (capture::StreamId id : capture::kAllStreams) {
        if (r.session.has(id)) {
            fmt::print("  {:7} from {}\n", capture::streamName(id), r.session.source(id).value_or("?"));
        }
    }
    if (!o.exportFrames.empty()) {
        std::error_code ec;
        std::filesystem::create_directories(o.exportFrames, ec);
        if (ec) {
            fail(fmt::format("cannot create {}: {}", o.exportFrames, ec.message()));
            return;
        }
    }
    auto framesTo = [&o](const char* name) {
        return [&o, name](const capture::Frame& f) -> Result<void> {
            if (o.exportFrames.empty()) {
                return {};
            }
            return capture::writeFrameImage(
                std::filesystem::path(o.exportFrames) / fmt::format("{}_{:06}.png", name, f.sequence), f);
        };
    };
    // The streams play together, each on its own thread, on the session's one clock; this thread shows the
    // records delivered so far (against the manifest's counts, in a complete session).
    std::atomic<std::uint64_t> delivered{0};
    std::atomic<int> running{0};
    auto counted = [&delivered](auto onItem) {
        return [&delivered, onItem](const auto& item) -> Result<void> {
            delivered.fetch_add(1, std::memory_order_relaxed);
            return onItem(item);
        };
    };
    std::uint64_t total = 0;
    for (capture::StreamId id :
         {capture::StreamId::Mouth, capture::StreamId::Eye, capture::StreamId::Imu, capture::StreamId::Audio}) {
        total += r.session.expectedRecords(id).value_or(0);
    }
    StreamReport mouth, eye, imu, audio;
    std::vector<std::thread> threads;
    auto start = [&](auto body) {
        running.fetch_add(1);
        threads.emplace_back([&running, body] {
            body();
            running.fetch_sub(1);
        });
    };
    if (r.mouth) {
        start([&] { mouth = play<capture::ReplayFrameSource, capture::Frame>(*r.mouth, counted(framesTo("mouth"))); });
    }
    if (r.eye) {
        start([&] { eye = play<capture::ReplayFrameSource, capture::Frame>(*r.eye, counted(framesTo("eye"))); });
    }
    if (r.imu) {
        start([&] {
            imu = play<capture::ReplayImuSource, capture::ImuSample>(
                *r.imu, counted([](const capture::ImuSample&) { return Result<void>(); }));
        });
    }
    if (r.audio) {
        start([&] {
            audio = play<capture::ReplayAudioSource, capture::AudioChunk>(
                *r.audio, counted([](const capture::AudioChunk&) { return Result<void>(); }));
        });
    }
    {
        Progress progress("replaying", total, "records");
        while (running.load() > 0) {
            progress.update(delivered.load(std::memory_order_relaxed));
            std::this_thread::sleep_for(std::chrono::milliseconds(100));
        }
    }
    for (std::thread& t : threads) {
        t.join();
    }
    if (r.mouth) {
        mouth.extra = fmt::format(", {} lost by the camera while recording", r.mouth->stats().dropped);
        printReport("mouth", "frames", mouth);
    }
    if (r.eye) {
        eye.extra = fmt::format(", {} lost by the camera while recording", r.eye->stats().dropped);
        printReport("eye", "frames", eye);
    }
    if (r.imu) {
        printReport("imu", "samples", imu);
    }
    if (r.audio) {
        printReport("audio", "chunks", audio);
    }
    Result<std::vector<capture::PromptCue>> cues = capture::readPrompts(r.session);
    if (cues) {
        fmt::print("  {:7} {} cues\n", "prompts", cues->size());
    }
    for (const StreamReport* s : {&mouth, &eye, &imu, &audio}) {
        if (s->error) {
            fail(s->error->message);
            return;
        }
    }
    if (!cues) {
        fail(cues.error().message);
        return;
    }
    if (!o.exportAudio.empty()) {
        Result<capture::AudioTrack> track = capture::readAudioTrack(r.session);
        if (!track) {
            fail(track.error().message);
            return;
        }
        if (Result<void> written =
                writeWav(o.exportAudio, track->samples, {.sampleRate = track->sampleRate, .channels = track->channels});
            !written) {
            fail(written.error().message);
            return;
        }
        fmt::print("audio written to {} ({:.2f} s, {:.2f} s of it silence for gaps)\n", o.exportAudio,
                   static_cast<double>(track->frames()) / track->sampleRate,
                   static_cast<double>(track->silenceFrames) / track->sampleRate);
    }
    if (!o.exportFrames.empty()) {
        fmt::print("frames written to {}\n", o.exportFrames);
    }
}

void setupReplay(CLI::App& cmd, GlobalOptions&) {
    static ReplayOptions o;
    cmd.description("Play a recorded session back, checking every record, and say what it holds");
    cmd.add_option("session", o.session, "The session folder")->required();
    cmd.add_option("--speed", o.speed, "Playback speed relative to the recording")->check(finiteIn(0.01, 100));
    cmd.add_flag("--fast", o.fast, "As fast as possible, ignoring the recorded timing");
    cmd.add_option("--export-frames", o.exportFrames, "Write every frame to this folder as PNG")->check(outputPath());
    cmd.add_option("--export-audio", o.exportAudio, "Write the audio to this WAV file")->check(outputPath());
    cmd.callback([] { replay(o); });
}

} // namespace

VKFACE_COMMAND(replay, setupReplay);

} // namespace vkface::tools
