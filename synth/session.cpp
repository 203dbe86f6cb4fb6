#include "synth/session.hpp"

#include "capture/replay.hpp"
#include "capture/session.hpp"

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace vkface::synth {

namespace fs = std::filesystem;

namespace {

std::int64_t nanoseconds(double seconds) {
    return std::llround(seconds * 1e9);
}

// The gyroscope's reading: the head's angular velocity in its own frame, from two rotations dt apart.
glm::vec3 angularVelocity(const glm::quat& from, const glm::quat& to, double dt) {
    glm::quat step = glm::inverse(from) * to;
    if (step.w < 0) {
        step = -step;
    }
    const float s = std::sqrt(std::max(0.0f, 1.0f - step.w * step.w));
    const float angle = 2.0f * std::atan2(s, step.w);
    if (s < 1e-9f) {
        return glm::vec3(2.0f * step.x, 2.0f * step.y, 2.0f * step.z) / static_cast<float>(dt);
    }
    return glm::vec3(step.x, step.y, step.z) / s * angle / static_cast<float>(dt);
}

Result<void> writeCamera(capture::SessionWriter& session, SyntheticHeadset& headset, const Take& take, Camera camera) {
    const CameraSize& size = camera == Camera::Mouth ? headset.options().mouth : headset.options().eye;
    const double fps = cameraFps(camera);
    const std::uint64_t frames = framesOver(camera, take.duration);
    for (std::uint64_t i = 0; i < frames; ++i) {
        const double t = static_cast<double>(i) / fps;
        Moment moment = take.at(t);
        moment.progress = t / take.duration;
        VKFACE_ASSIGN(renderer::Image image, headset.frame(camera, moment, i));
        capture::Frame frame;
        frame.timeNs = nanoseconds(t);
        frame.sequence = i;
        frame.reshape(size.width, size.height,
                      camera == Camera::Mouth ? capture::PixelFormat::Rgb8 : capture::PixelFormat::Gray8);
        frame.pixels = std::move(image.pixels);
        VKFACE_TRY(
            session.writeFrame(camera == Camera::Mouth ? capture::StreamId::Mouth : capture::StreamId::Eye, frame));
    }
    return {};
}

// Converts a recorded frame to the stored layout: shrunk to the field, the margin repeating the edge.
renderer::Image storedImage(const capture::Frame& frame, Camera camera) {
    const int type = frame.format == capture::PixelFormat::Gray8 ? CV_8UC1
                     : (frame.format == capture::PixelFormat::Rgb8 || frame.format == capture::PixelFormat::Bgr8)
                         ? CV_8UC3
                         : CV_8UC4;
    const cv::Mat source(static_cast<int>(frame.height), static_cast<int>(frame.width), type,
                         const_cast<std::uint8_t*>(frame.pixels.data()), frame.rowBytes);
    cv::Mat converted;
    const bool rgb = camera == Camera::Mouth;
    switch (frame.format) {
    case capture::PixelFormat::Gray8:
        if (rgb) {
            cv::cvtColor(source, converted, cv::COLOR_GRAY2RGB);
        } else {
            converted = source;
        }
        break;
    case capture::PixelFormat::Rgb8:
        if (rgb) {
            converted = source;
        } else {
            cv::cvtColor(source, converted, cv::COLOR_RGB2GRAY);
        }
        break;
    case capture::PixelFormat::Bgr8:
        cv::cvtColor(source, converted, rgb ? cv::COLOR_BGR2RGB : cv::COLOR_BGR2GRAY);
        break;
    case capture::PixelFormat::Rgba8:
        cv::cvtColor(source, converted, rgb ? cv::COLOR_RGBA2RGB : cv::COLOR_RGBA2GRAY);
        break;
    case capture::PixelFormat::Bgra8:
        cv::cvtColor(source, converted, rgb ? cv::COLOR_BGRA2RGB : cv::COLOR_BGRA2GRAY);
        break;
    }
    const StoredLayout l = storedLayout(camera);
    cv::Mat field, stored;
    cv::resize(converted, field, cv::Size(static_cast<int>(l.fieldWidth), static_cast<int>(l.fieldHeight)), 0, 0,
               cv::INTER_AREA);
    cv::copyMakeBorder(field, stored, static_cast<int>(l.fieldY), static_cast<int>(l.height - l.fieldHeight - l.fieldY),
                       static_cast<int>(l.fieldX), static_cast<int>(l.width - l.fieldWidth - l.fieldX),
                       cv::BORDER_REPLICATE);
    renderer::Image out;
    out.width = l.width;
    out.height = l.height;
    out.channels = storedChannels(camera);
    out.pixels.assign(stored.data, stored.data + stored.total() * stored.elemSize());
    return out;
}

// The labels at time t, interpolated linearly between the rows around it; nullopt outside their span
// (half a frame either side).
std::optional<std::pair<Weights, float>> labelsAt(const rig::LabelTable& labels, double t) {
    if (labels.rows() == 0) {
        return std::nullopt;
    }
    const double step =
        labels.rows() > 1 ? (labels.times.back() - labels.times.front()) / double(labels.rows() - 1) : 0;
    if (t < labels.times.front() - 0.5 * step - 1e-9 || t > labels.times.back() + 0.5 * step + 1e-9) {
        return std::nullopt;
    }
    const auto upper =
        static_cast<std::size_t>(std::upper_bound(labels.times.begin(), labels.times.end(), t) - labels.times.begin());
    const std::size_t hi = std::min(upper, labels.rows() - 1);
    const std::size_t lo = upper == 0 ? 0 : upper - 1;
    const double span = labels.times[hi] - labels.times[lo];
    const double f = hi == lo ? 0.0 : std::clamp((t - labels.times[lo]) / span, 0.0, 1.0);
    Weights w{};
    for (std::size_t c = 0; c < labels.shapes.size(); ++c) {
        w[labels.shapes[c]] = static_cast<float>((1 - f) * labels.weight(lo, c) + f * labels.weight(hi, c));
    }
    const float neutral = static_cast<float>((1 - f) * labels.neutral[lo] + f * labels.neutral[hi]);
    return std::pair{w, neutral};
}

} // namespace

Result<void> writeSession(DeviceContext& device, const fs::path& folder, const Identity& identity,
                          const SessionConditions& conditions, const Take& take, const align::Audio& audio,
                          const SessionWriteOptions& options) {
    if (!(take.duration > 0) || !take.at) {
        return makeError("a session needs a performance with a duration");
    }
    if (!(options.imuRate > 0) || !(options.audioChunk > 0)) {
        return makeError("the IMU rate and the audio chunk length must be positive");
    }
    HeadsetOptions cameras = options.cameras;
    cameras.session = take.session;
    VKFACE_ASSIGN(std::unique_ptr<SyntheticHeadset> headset,
                  SyntheticHeadset::create(device, identity, conditions, cameras));
    const std::string who = fmt::format("synthetic subject {}, session {}", identity.seed, take.session);
    capture::SessionLayout layout;
    layout.with(capture::StreamId::Mouth, "mouth camera of the " + who)
        .with(capture::StreamId::Eye, "eye camera of the " + who)
        .with(capture::StreamId::Imu, "head motion of the " + who);
    if (!audio.samples.empty()) {
        layout.with(capture::StreamId::Audio, "voice of the " + who);
    }
    VKFACE_ASSIGN(std::unique_ptr<capture::SessionWriter> session, capture::SessionWriter::create(folder, layout));

    Result<void> written = [&]() -> Result<void> {
        VKFACE_TRY(writeCamera(*session, *headset, take, Camera::Mouth));
        VKFACE_TRY(writeCamera(*session, *headset, take, Camera::Eye));
        const double dt = 1.0 / options.imuRate;
        const auto imuSamples = static_cast<std::uint64_t>(std::floor(take.duration * options.imuRate)) + 1;
        for (std::uint64_t i = 0; i < imuSamples; ++i) {
            const double t = static_cast<double>(i) * dt;
            const glm::quat head = take.at(t).head;
            // A forward difference, backward at the end of the take.
            const double t0 = std::min(t, take.duration - dt), t1 = t0 + dt;
            const glm::vec3 gyro = angularVelocity(take.at(t0).head, take.at(t1).head, dt);
            const glm::vec3 gravity = glm::inverse(head) * glm::vec3(0.0f, 9.81f, 0.0f);
            capture::ImuSample sample;
            sample.timeNs = nanoseconds(t);
            sample.gyro = {gyro.x, gyro.y, gyro.z};
            sample.accel = {gravity.x, gravity.y, gravity.z};
            VKFACE_TRY(session->writeImu(sample));
        }
        const auto chunk = static_cast<std::size_t>(std::max(1.0, std::round(options.audioChunk * audio.sampleRate)));
        for (std::size_t start = 0; start < audio.samples.size(); start += chunk) {
            capture::AudioChunk c;
            c.timeNs = nanoseconds(static_cast<double>(start) / audio.sampleRate);
            c.sampleRate = static_cast<std::uint32_t>(std::lround(audio.sampleRate));
            c.channels = 1;
            const std::size_t end = std::min(start + chunk, audio.samples.size());
            for (std::size_t s = start; s < end; ++s) {
                c.samples.push_back(
                    static_cast<std::int16_t>(std::lround(std::clamp(audio.samples[s], -1.0f, 1.0f) * 32767.0f)));
            }
            VKFACE_TRY(session->writeAudio(c));
        }
        return {};
    }();
    Result<void> finished = session->finish(written ? "the performance ended" : written.error().message);
    if (!written) {
        return written;
    }
    return finished;
}

Result<FromSessionSummary> datasetFromSession(const fs::path& sessionFolder, const rig::LabelTable& labels,
                                              const fs::path& folder, const FromSessionOptions& options) {
    VKFACE_ASSIGN(std::unique_ptr<capture::Replay> replay, capture::openReplay(sessionFolder, {.speed = 0}));
    if (!replay->mouth && !replay->eye) {
        return makeError(fmt::format("{} has no camera stream to make a dataset of", sessionFolder.string()));
    }
    // The labels' clock starts with the audio the alignment heard.
    std::optional<std::int64_t> zeroNs;
    if (replay->audio) {
        capture::AudioChunk chunk;
        while (true) {
            VKFACE_ASSIGN(capture::SourceEvent event, replay->audio->next(chunk));
            if (event == capture::SourceEvent::Frame) {
                zeroNs = chunk.timeNs;
                break;
            }
            if (event == capture::SourceEvent::End) {
                break;
            }
        }
    }

    DatasetOptions datasetOptions = options.dataset;
    datasetOptions.mouth = replay->mouth != nullptr;
    datasetOptions.eye = replay->eye != nullptr;
    datasetOptions.description["margin"] = "repeated edge (a recording: the camera saw no further)";
    VKFACE_ASSIGN(std::unique_ptr<DatasetWriter> writer, DatasetWriter::create(folder, datasetOptions));

    // Read each camera whole (both fit in memory only for short sessions, so one camera at a time).
    FromSessionSummary summary;
    std::array<std::vector<std::pair<double, renderer::Image>>, 2> frames;
    for (Camera camera : {Camera::Mouth, Camera::Eye}) {
        capture::ReplayFrameSource* source = camera == Camera::Mouth ? replay->mouth.get() : replay->eye.get();
        if (!source) {
            continue;
        }
        capture::Frame frame;
        while (true) {
            VKFACE_ASSIGN(capture::SourceEvent event, source->next(frame));
            if (event == capture::SourceEvent::End) {
                break;
            }
            if (event != capture::SourceEvent::Frame) {
                continue;
            }
            if (!zeroNs) {
                zeroNs = frame.timeNs;
            }
            frames[static_cast<int>(camera)].emplace_back(static_cast<double>(frame.timeNs - *zeroNs) * 1e-9,
                                                          storedImage(frame, camera));
        }
    }
    Sequence sequence;
    sequence.identity = options.identity;
    sequence.split = options.split;
    sequence.about = {{"source", "recording"}, {"session", sessionFolder.string()}};
    VKFACE_TRY(writer->beginSequence(std::move(sequence)));
    // Both cameras in time order, as the dataset's sequences are.
    std::array<std::size_t, 2> next{};
    while (next[0] < frames[0].size() || next[1] < frames[1].size()) {
        const bool mouth = next[0] < frames[0].size() &&
                           (next[1] >= frames[1].size() || frames[0][next[0]].first <= frames[1][next[1]].first);
        const Camera camera = mouth ? Camera::Mouth : Camera::Eye;
        auto& [t, image] = frames[static_cast<int>(camera)][next[static_cast<int>(camera)]++];
        const std::optional<std::pair<Weights, float>> label = labelsAt(labels, t);
        if (!label || t < 0) {
            ++summary.skipped[static_cast<int>(camera)];
            continue;
        }
        VKFACE_TRY(writer->addFrame(camera, t, std::move(image), label->first, label->second));
        ++summary.frames[static_cast<int>(camera)];
    }
    VKFACE_TRY(writer->endSequence());
    if (summary.frames[0] + summary.frames[1] == 0) {
        return makeError(fmt::format("no frame of {} falls within the labels' {:.3f} s to {:.3f} s: are they its "
                                     "labels?",
                                     sessionFolder.string(), labels.times.front(), labels.times.back()));
    }
    VKFACE_TRY(writer->finish());
    return summary;
}

} // namespace vkface::synth
