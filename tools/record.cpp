// `vkface record`: records a training session from the headset (mouth camera, eye camera, IMU, microphone)
// while showing the subject the prompts of the paper's protocol. Needs the hardware: without a camera or
// microphone it stops at once and says what is missing.
#include "capture/audio.hpp"
#include "capture/hid_imu.hpp"
#include "capture/prompts.hpp"
#include "capture/session_recorder.hpp"
#include "capture/v4l2_camera.hpp"
#include "tools/commands.hpp"
#include "tools/lib/shared_data.hpp"
#include "tools/options.hpp"

#include <atomic>
#include <chrono>
#include <csignal>
#include <fmt/format.h>
#include <thread>

namespace vkface::tools {

namespace {

struct RecordOptions {
    std::string out;
    std::string mouth = "auto";
    std::string eye = "none";
    std::string imu = "none";
    double imuGyroScale = 0;
    double imuAccelScale = 0;
    std::string imuAxes;
    std::string audio = "default";
    std::string sentences = sharedData("data/harvard-sentences.txt").string();
    bool noPrompts = false;
    std::size_t firstSentence = 0;
    std::size_t sentenceCount = 30;
    int repetitions = 2;
    double duration = 0;
    std::string codec = "zstd";
    bool libv4l2 = false;
};

std::atomic<bool> gInterrupted{false};

void onInterrupt(int) {
    gInterrupted.store(true);
}

// Waits `seconds`, returning early (false) when the recording stopped or the user interrupted it.
bool waitWhileRecording(const capture::SessionRecorder& recorder, double seconds) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
        if (recorder.stopped() || gInterrupted.load()) {
            return false;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return true;
}

Result<std::unique_ptr<capture::V4l2Camera>> openCamera(capture::V4l2Api& api, std::string device,
                                                        capture::CameraRequest request, const char* role) {
    if (device == "auto") {
        const std::vector<capture::V4l2DeviceInfo> cameras = capture::listCameras(api);
        if (cameras.empty()) {
            return makeError(fmt::format("no camera found: vkface record needs the {} camera; connect it, or name it "
                                         "with --{} /dev/videoN (`vkface cameras` lists the cameras)",
                                         role, role));
        }
        device = cameras.front().path;
    }
    capture::CameraOptions options;
    options.device = device;
    options.request = request;
    Result<std::unique_ptr<capture::V4l2Camera>> camera = capture::V4l2Camera::open(api, options);
    if (!camera) {
        return std::move(camera).error().context(fmt::format("the {} camera", role));
    }
    return camera;
}

// The IMU's report layout: the known one for its VID:PID (or the generic one), with the user's overrides.
Result<capture::HidImuOptions> hidImuOptions(const RecordOptions& o) {
    capture::HidImuOptions options{.device = o.imu};
    if (o.imuGyroScale == 0 && o.imuAccelScale == 0 && o.imuAxes.empty()) {
        return options;
    }
    VKFACE_ASSIGN(capture::HidSelector selector, capture::parseHidSelector(o.imu));
    VKFACE_ASSIGN(capture::HidDeviceInfo info, capture::findHidDevice(capture::systemHid(), selector));
    capture::ImuReportLayout layout = capture::imuLayoutFor(info.vendorId, info.productId);
    if (o.imuGyroScale > 0) {
        layout.gyroScale = o.imuGyroScale;
    }
    if (o.imuAccelScale > 0) {
        layout.accelScale = o.imuAccelScale;
    }
    if (!o.imuAxes.empty()) {
        VKFACE_ASSIGN(capture::ImuAxes axes, capture::parseImuAxes(o.imuAxes));
        layout.gyroAxes = axes;
        layout.accelAxes = axes;
    }
    layout.name += " (adjusted)";
    options.layout = layout;
    return options;
}

void printSummary(const capture::RecordingSummary& summary, const std::string& folder) {
    fmt::print("recording stopped: {}\n", summary.stopReason);
    for (capture::StreamId id : capture::kAllStreams) {
        const auto& s = summary.streams[static_cast<std::size_t>(id)];
        if (s) {
            fmt::print("  {:8} {} records; {} lost, {} gaps, {} reconnects\n", capture::streamName(id), s->records,
                       s->source.dropped, s->source.gaps, s->source.reconnects);
        }
    }
    fmt::print("session: {} (replay it with `vkface replay {}`)\n", folder, folder);
}

void record(const RecordOptions& o) {
    std::optional<capture::VideoCodec> codec = capture::parseVideoCodec(o.codec);
    if (!codec) {
        fail(fmt::format("unknown codec '{}': use zstd or raw", o.codec));
        return;
    }
    std::vector<capture::Prompt> prompts;
    if (!o.noPrompts) {
        if (o.sentences.empty()) {
            fail("pass --sentences FILE (the Harvard sentences, one per line), or --no-prompts to record without "
                 "the prompt script");
            return;
        }
        Result<std::vector<std::string>> sentences = capture::loadSentences(o.sentences);
        if (!sentences) {
            fail(sentences.error().message);
            return;
        }
        capture::PromptPlanOptions plan;
        plan.firstSentence = o.firstSentence;
        plan.sentenceCount = o.sentenceCount;
        plan.repetitions = o.repetitions;
        Result<std::vector<capture::Prompt>> planned = capture::planPrompts(*sentences, plan);
        if (!planned) {
            fail(planned.error().message);
            return;
        }
        prompts = std::move(planned).value();
    }

    capture::V4l2Api& v4l2 = o.libv4l2 ? capture::libV4l2() : capture::kernelV4l2();
    Result<std::unique_ptr<capture::V4l2Camera>> mouth =
        openCamera(v4l2, o.mouth, capture::mouthCameraRequest(), "mouth");
    if (!mouth) {
        fail(mouth.error().message);
        return;
    }
    std::unique_ptr<capture::V4l2Camera> eye;
    if (o.eye != "none") {
        Result<std::unique_ptr<capture::V4l2Camera>> opened =
            openCamera(v4l2, o.eye, capture::eyeCameraRequest(), "eye");
        if (!opened) {
            fail(opened.error().message);
            return;
        }
        eye = std::move(opened).value();
    }
    std::unique_ptr<capture::HidImu> imu;
    if (o.imu != "none") {
        Result<capture::HidImuOptions> imuOptions = hidImuOptions(o);
        if (!imuOptions) {
            fail(imuOptions.error().message);
            return;
        }
        Result<std::unique_ptr<capture::HidImu>> opened = capture::HidImu::open(capture::systemHid(), *imuOptions);
        if (!opened) {
            fail(std::move(opened).error().context("the IMU").message);
            return;
        }
        imu = std::move(opened).value();
    }
    std::unique_ptr<capture::AlsaAudio> audio;
    if (o.audio != "none") {
        Result<std::unique_ptr<capture::AlsaAudio>> opened = capture::AlsaAudio::open({.device = o.audio});
        if (!opened) {
            fail(opened.error().message);
            return;
        }
        audio = std::move(opened).value();
    }

    // Past a file size limit, writes fail with EFBIG (and the recording stops cleanly) instead of the
    // process being killed.
    std::signal(SIGXFSZ, SIG_IGN);
    std::signal(SIGINT, onInterrupt);
    std::signal(SIGTERM, onInterrupt);
    capture::SessionRecorderOptions options;
    options.session.codec = *codec;
    options.prompts = !prompts.empty();
    Result<std::unique_ptr<capture::SessionRecorder>> started =
        capture::SessionRecorder::start(o.out, {mouth->get(), eye.get(), imu.get(), audio.get()}, options);
    if (!started) {
        fail(started.error().message);
        return;
    }
    capture::SessionRecorder& recorder = **started;
    fmt::print("recording to {}\n", o.out);
    fmt::print("  mouth: {}\n", (*mouth)->describe());
    if (eye) {
        fmt::print("  eye:   {}\n", eye->describe());
    }
    if (imu) {
        fmt::print("  imu:   {}\n", imu->describe());
    }
    if (audio) {
        fmt::print("  audio: {}\n", audio->describe());
    }
    fmt::print("press Ctrl-C to stop\n\n");

    std::string reason = "the prompt script ended";
    bool going = true;
    for (std::size_t i = 0; i < prompts.size() && going; ++i) {
        const capture::Prompt& p = prompts[i];
        for (std::size_t step = 0; step < p.steps.size() && going; ++step) {
            fmt::print("[{}/{}] {}\n", i + 1, prompts.size(), p.steps[step].instruction);
            std::fflush(stdout);
            going = recorder.cue(p.cue(step)).ok() && waitWhileRecording(recorder, p.steps[step].seconds);
        }
    }
    if (prompts.empty()) {
        reason = o.duration > 0 ? fmt::format("{} s recorded", o.duration) : "stopped by the user";
        waitWhileRecording(recorder, o.duration > 0 ? o.duration : 1e9);
    }
    if (gInterrupted.load()) {
        reason = "stopped by the user";
    }
    Result<capture::RecordingSummary> summary = recorder.stop(reason);
    if (!summary) {
        fail(summary.error().message);
        fmt::print("the session in {} keeps what was recorded before that\n", o.out);
        return;
    }
    printSummary(*summary, o.out);
}

void setupRecord(CLI::App& cmd, GlobalOptions&) {
    static RecordOptions o;
    cmd.description("Record a training session from the headset: mouth and eye video, IMU, audio and the prompts");
    cmd.add_option("-o,--out", o.out, "New session folder")->required()->check(outputPath());
    cmd.add_option("--mouth", o.mouth, "Mouth camera: /dev/videoN, part of its name, or auto (the first camera)");
    cmd.add_option("--eye", o.eye, "Eye camera: /dev/videoN or part of its name; none to skip");
    cmd.add_option("--imu", o.imu, "Headset IMU: VID:PID (hexadecimal) or /dev/hidrawN; none to skip");
    cmd.add_option("--imu-gyro-scale", o.imuGyroScale, "IMU gyroscope scale, rad/s per count (default: the layout's)")
        ->check(finiteIn(0, 1e3));
    cmd.add_option("--imu-accel-scale", o.imuAccelScale, "IMU accelerometer scale, m/s² per count")
        ->check(finiteIn(0, 1e3));
    cmd.add_option("--imu-axes", o.imuAxes, "Head axes (x left, y up, z forward) from sensor axes, e.g. -x,z,y");
    cmd.add_option("--audio", o.audio, "Microphone: an ALSA capture device (default, hw:1,0); none to skip");
    cmd.add_option("--sentences", o.sentences, "The Harvard sentences, one per line")->capture_default_str();
    cmd.add_flag("--no-prompts", o.noPrompts, "Record freely (for --duration seconds, or until Ctrl-C)");
    cmd.add_option("--first-sentence", o.firstSentence, "First sentence to read (0-based line)")
        ->check(countIn(0, 1'000'000));
    cmd.add_option("--sentence-count", o.sentenceCount, "How many sentences (the paper: 30)")
        ->check(countIn(1, 1'000'000));
    cmd.add_option("--repetitions", o.repetitions, "Repetitions of each FACS expression (the paper: 2)")
        ->check(countIn(1, 100));
    cmd.add_option("--duration", o.duration, "Seconds to record with --no-prompts (default: until Ctrl-C)")
        ->check(finiteIn(0, 7 * 86400));
    cmd.add_option("--codec", o.codec, "Video: zstd (lossless, compressed) or raw");
    cmd.add_flag("--libv4l2", o.libv4l2, "Open cameras through libv4l2 (converts more formats)");
    cmd.callback([] { record(o); });
}

} // namespace

VKFACE_COMMAND(record, setupRecord);

} // namespace vkface::tools
