#include "live/synthetic_source.hpp"

#include "capture/clock.hpp"
#include "synth/headset.hpp"
#include "synth/performance.hpp"

#include <fmt/format.h>

#include <cmath>
#include <mutex>

namespace vkface::live {

const std::vector<std::string>& builtInSentences() {
    static const std::vector<std::string> sentences = {
        "The birch canoe slid on the smooth planks.",
        "Glue the sheet to the dark blue background.",
        "It's easy to tell the depth of a well.",
        "These days a chicken leg is a rare dish.",
    };
    return sentences;
}

namespace {

// What both cameras share: the headset (one thread at a time), the performance and the session's start.
struct SyntheticUser {
    std::unique_ptr<DeviceContext> device;
    std::unique_ptr<synth::SyntheticHeadset> headset;
    synth::Performance performance;
    double seconds = 0;
    bool paced = true;
    std::mutex mutex;
    std::optional<std::int64_t> startNs; // session-clock time of performance time 0 (paced)

    std::int64_t start() {
        std::lock_guard lock(mutex);
        if (!startNs) {
            startNs = paced ? capture::monotonicNs() : 0;
        }
        return *startNs;
    }
};

class SyntheticCamera final : public capture::FrameSource {
public:
    SyntheticCamera(std::shared_ptr<SyntheticUser> user, bool mouth, double fps)
        : user_(std::move(user))
        , mouth_(mouth)
        , fps_(fps) {}

    Result<capture::SourceEvent> next(capture::Frame& frame) override {
        const std::int64_t start = user_->start();
        std::uint64_t index = next_;
        if (user_->paced) {
            // The newest frame due now, never an earlier one than the next in turn.
            const double elapsed = double(capture::monotonicNs() - start) * 1e-9;
            const auto due = static_cast<std::uint64_t>(std::floor(elapsed * fps_));
            if (due > index) {
                stats_.dropped += due - index;
                frame.droppedBefore = std::uint32_t(due - index);
                index = due;
            } else {
                frame.droppedBefore = 0;
            }
        }
        const double t = double(index) / fps_;
        if (t > user_->seconds || t > user_->performance.duration) {
            return capture::SourceEvent::End;
        }
        const std::int64_t timeNs = start + std::int64_t(std::llround(t * 1e9));
        if (user_->paced) {
            capture::sleepUntilNs(timeNs);
        }
        const synth::Performance& p = user_->performance;
        synth::Moment moment;
        moment.weights = p.weightsAt(t);
        moment.neutral = p.neutralAt(t);
        moment.head = p.headAt(t);
        moment.gaze = p.gazeAt(t);
        moment.progress = p.duration > 0 ? t / p.duration : 0.0;
        Result<renderer::Image> image = Error{};
        {
            std::lock_guard lock(user_->mutex);
            image = user_->headset->frame(mouth_ ? synth::Camera::Mouth : synth::Camera::Eye, moment, index);
        }
        if (!image) {
            return std::move(image).error().context(fmt::format("rendering the synthetic {} camera", name()));
        }
        frame.reshape(image->width, image->height,
                      image->channels == 1 ? capture::PixelFormat::Gray8 : capture::PixelFormat::Rgb8);
        VKFACE_CHECK(frame.pixels.size() == image->pixels.size());
        std::copy(image->pixels.begin(), image->pixels.end(), frame.pixels.begin());
        frame.timeNs = timeNs;
        frame.sequence = index;
        next_ = index + 1;
        ++stats_.delivered;
        return capture::SourceEvent::Frame;
    }

    std::string describe() const override { return fmt::format("synthetic {} camera, {:.0f} fps", name(), fps_); }
    capture::SourceStats stats() const override { return stats_; }

private:
    const char* name() const { return mouth_ ? "mouth" : "eye"; }
    std::shared_ptr<SyntheticUser> user_;
    bool mouth_;
    double fps_;
    std::uint64_t next_ = 0;
    capture::SourceStats stats_;
};

} // namespace

Result<LiveSources> openSyntheticSources(const SyntheticOptions& o) {
    auto user = std::make_shared<SyntheticUser>();
    const std::uint32_t seed = synth::identitySeed(synth::Split::HeldOut, o.subject);
    const synth::Identity identity = synth::Identity::random(seed);
    const synth::Script script = synth::Script::protocol(builtInSentences(), seed, 1);
    VKFACE_ASSIGN(user->performance, synth::perform(identity, script));
    user->seconds = o.seconds > 0 ? o.seconds : user->performance.duration;
    user->paced = o.paced;
    VKFACE_ASSIGN(user->device, DeviceContext::create(o.device));
    synth::HeadsetOptions headset;
    headset.mouth = {o.mouthWidth, o.mouthHeight, 1.0f};
    headset.eye = {o.eyeWidth, o.eyeHeight, 1.0f};
    VKFACE_ASSIGN(user->headset,
                  synth::SyntheticHeadset::create(*user->device, identity, identity.conditions(0), headset));
    LiveSources s;
    s.mouth = std::make_unique<SyntheticCamera>(user, true, synth::kMouthFps);
    s.eye = std::make_unique<SyntheticCamera>(user, false, synth::kEyeFps);
    SyntheticUser* u = user.get();
    s.truth = [u](std::int64_t timeNs) -> std::optional<RigWeights> {
        const double t = double(timeNs - u->start()) * 1e-9;
        const synth::Weights w = u->performance.weightsAt(t);
        RigWeights out;
        std::copy(w.begin(), w.end(), out.begin());
        return out;
    };
    s.head = [u](std::int64_t timeNs) -> std::optional<glm::dquat> {
        return glm::dquat(u->performance.headAt(double(timeNs - u->start()) * 1e-9));
    };
    s.sampleFrames = [u](capture::Frame& mouth, capture::Frame& eye) -> Result<void> {
        std::lock_guard lock(u->mutex);
        for (auto [camera, frame] : {std::pair{synth::Camera::Mouth, &mouth}, std::pair{synth::Camera::Eye, &eye}}) {
            synth::Moment moment;
            moment.weights = u->performance.weightsAt(0);
            moment.head = u->performance.headAt(0);
            moment.gaze = u->performance.gazeAt(0);
            VKFACE_ASSIGN(renderer::Image image, u->headset->frame(camera, moment, 0));
            frame->reshape(image.width, image.height,
                           image.channels == 1 ? capture::PixelFormat::Gray8 : capture::PixelFormat::Rgb8);
            std::copy(image.pixels.begin(), image.pixels.end(), frame->pixels.begin());
        }
        return {};
    };
    s.paced = o.paced;
    s.description =
        fmt::format("the synthetic user (held-out subject {}, seed {}): {:.1f} s of a {:.1f} s "
                    "performance of {} sentences, expressions, blinks, gaze and head motion{}",
                    o.subject, seed, std::min(user->seconds, user->performance.duration), user->performance.duration,
                    builtInSentences().size(), o.paced ? ", in real time" : ", as fast as it is read");
    s.owner = user;
    return s;
}

} // namespace vkface::live
