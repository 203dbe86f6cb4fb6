// The synthetic user's gaze: fixations and saccades at human rates and speeds, deterministic from the seed,
// part of the performance, and seen by the eye camera (and only by it).
#include "synth/gaze.hpp"
#include "synth/headset.hpp"
#include "synth/performance.hpp"

#include "tests/synth/synth_fixture.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

namespace vkface::synth {
namespace {

constexpr double kRate = 240;

double degreesBetween(const renderer::Gaze& a, const renderer::Gaze& b) {
    return glm::degrees(std::hypot(b.yaw - a.yaw, b.pitch - a.pitch));
}

// Saccades: the stretches where the gaze moves faster than 30°/s, with their durations and amplitudes.
struct Saccade {
    double start = 0, seconds = 0, degrees = 0, peakSpeed = 0;
};
std::vector<Saccade> saccadesOf(const std::vector<renderer::Gaze>& gaze) {
    std::vector<Saccade> out;
    bool moving = false;
    for (std::size_t i = 1; i < gaze.size(); ++i) {
        const double speed = degreesBetween(gaze[i - 1], gaze[i]) * kRate;
        if (speed > 30 && !moving) {
            out.push_back({static_cast<double>(i - 1) / kRate, 0, 0, 0});
            moving = true;
        }
        if (moving) {
            Saccade& s = out.back();
            s.seconds += 1 / kRate;
            s.degrees += degreesBetween(gaze[i - 1], gaze[i]);
            s.peakSpeed = std::max(s.peakSpeed, speed);
            moving = speed > 30;
        }
    }
    return out;
}

TEST(Gaze, FixationsAndSaccadesAtHumanRatesAndSpeeds) {
    const double seconds = 120;
    const std::vector<renderer::Gaze> gaze = gazeCurve(5, seconds, 1.0, kRate);
    ASSERT_EQ(gaze.size(), static_cast<std::size_t>(seconds * kRate) + 1);
    for (const renderer::Gaze& g : gaze) {
        ASSERT_LE(std::abs(glm::degrees(g.yaw)), kMaxGazeYawDegrees + 1);
        ASSERT_LE(std::abs(glm::degrees(g.pitch)), kMaxGazePitchDegrees + 1);
    }
    const std::vector<Saccade> saccades = saccadesOf(gaze);
    // People make about one to four saccades a second.
    const double perSecond = static_cast<double>(saccades.size()) / seconds;
    EXPECT_GT(perSecond, 0.8);
    EXPECT_LT(perSecond, 4.0);
    double largest = 0;
    for (std::size_t k = 0; k < saccades.size(); ++k) {
        const Saccade& s = saccades[k];
        largest = std::max(largest, s.degrees);
        // Main sequence: 21 ms + 2.2 ms/degree (within the curve's sampling and the 30°/s threshold).
        EXPECT_LE(s.seconds, kSaccadeBaseSeconds + kSaccadeSecondsPerDegree * s.degrees + 2 / kRate) << k;
        EXPECT_LT(s.peakSpeed, 800) << "no eye turns faster than about 700°/s";
        if (k > 0) {
            const double fixation = s.start - (saccades[k - 1].start + saccades[k - 1].seconds);
            EXPECT_GE(fixation, kMinFixationSeconds - 2 / kRate) << k;
            EXPECT_LE(fixation, kMaxFixationSeconds + 2 / kRate) << k;
        }
    }
    EXPECT_GT(largest, 15) << "the eyes look around, not only near the centre";

    // A faster subject fixates for less time.
    EXPECT_GT(saccadesOf(gazeCurve(5, seconds, 2.0, kRate)).size(), saccades.size());
}

TEST(Gaze, TheSameSeedGivesTheSameCurve) {
    const std::vector<renderer::Gaze> a = gazeCurve(9, 20, 1.0, kRate);
    const std::vector<renderer::Gaze> b = gazeCurve(9, 20, 1.0, kRate);
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(renderer::Gaze)), 0);
    const std::vector<renderer::Gaze> c = gazeCurve(10, 20, 1.0, kRate);
    EXPECT_NE(std::memcmp(a.data(), c.data(), a.size() * sizeof(renderer::Gaze)), 0);
}

TEST(Gaze, APerformanceLooksAroundTheSameWayEachTime) {
    Script script;
    script.items.push_back({.kind = SegmentKind::Neutral, .text = {}, .seconds = 6, .overlay = {}});
    const Identity subject = Identity::random(identitySeed(Split::Training, 2));
    const Result<Performance> a = perform(subject, script);
    const Result<Performance> b = perform(subject, script);
    ASSERT_TRUE(a && b) << (a ? "" : a.error().message);
    ASSERT_EQ(a->gaze.size(), a->sampleCount());
    ASSERT_EQ(a->gaze.size(), b->gaze.size());
    EXPECT_EQ(std::memcmp(a->gaze.data(), b->gaze.data(), a->gaze.size() * sizeof(renderer::Gaze)), 0);
    EXPECT_FALSE(saccadesOf(a->gaze).empty());
    const renderer::Gaze mid = a->gazeAt(3.0);
    EXPECT_EQ(std::memcmp(&mid, &a->gaze[static_cast<std::size_t>(3.0 * Performance::kCurveRate)], sizeof(mid)), 0);
}

TEST(Gaze, TheEyeballTurnsAboutItsCentreTowardsTheGaze) {
    const glm::vec3 centre(0.03f, 0.0f, 0.05f);
    const glm::vec3 front = centre + glm::vec3(0.0f, 0.0f, 0.012f);
    const glm::mat4 left = renderer::eyeballTurn({glm::radians(30.0f), 0.0f}, centre);
    const glm::mat4 up = renderer::eyeballTurn({0.0f, glm::radians(30.0f)}, centre);
    const glm::vec3 l = glm::vec3(left * glm::vec4(front, 1.0f)) - centre;
    const glm::vec3 u = glm::vec3(up * glm::vec4(front, 1.0f)) - centre;
    EXPECT_NEAR(l.x, 0.012f * std::sin(glm::radians(30.0f)), 1e-6) << "yaw looks towards the head's left (+X)";
    EXPECT_NEAR(u.y, 0.012f * std::sin(glm::radians(30.0f)), 1e-6) << "pitch looks up";
    EXPECT_NEAR(glm::length(l), 0.012f, 1e-6) << "a rigid turn: the eyeball keeps its size";
    const glm::vec3 c = glm::vec3(left * glm::vec4(centre, 1.0f));
    EXPECT_NEAR(glm::length(c - centre), 0.0f, 1e-7);
    // Beyond the eye's range of motion it stops.
    EXPECT_EQ(renderer::eyeballTurn({3.0f, 0.0f}, centre),
              renderer::eyeballTurn({renderer::kMaxGazeRadians, 0.0f}, centre));
}

class GazeRenderTest : public vkface::testing::DeviceTest {};

TEST_F(GazeRenderTest, TheEyeCameraSeesTheEyesTurnAndTheMouthCameraDoesNot) {
    SessionConditions conditions = testing::testConditions();
    conditions.noise = 0;
    HeadsetOptions o;
    o.mouth = {80, 60, 1.2f};
    o.eye = {96, 72, 1.2f};
    Result<std::unique_ptr<SyntheticHeadset>> headset =
        SyntheticHeadset::create(device(), testing::testIdentity(5), conditions, o);
    ASSERT_TRUE(headset) << headset.error().message;
    Moment ahead = testing::testMoment(0.0);
    ahead.gaze = {};
    Moment left = ahead, down = ahead;
    left.gaze.yaw = glm::radians(20.0f);
    down.gaze.pitch = glm::radians(-15.0f);
    auto a = (*headset)->frame(Camera::Eye, ahead, 0);
    auto l = (*headset)->frame(Camera::Eye, left, 0);
    auto d = (*headset)->frame(Camera::Eye, down, 0);
    auto l2 = (*headset)->frame(Camera::Eye, left, 0);
    ASSERT_TRUE(a && l && d && l2);
    EXPECT_EQ(l->pixels, l2->pixels);
    // The iris and pupil move within the lids' opening (about a tenth of the stored image): a patch of the
    // image changes, the rest stays.
    const renderer::ImageDifference turned = renderer::compareImages(*a, *l, 16);
    EXPECT_GT(turned.fractionOver, 0.005) << "looking left moves the iris";
    EXPECT_LT(turned.fractionOver, 0.1) << "only the eye changes, not the whole view";
    EXPECT_GT(renderer::compareImages(*a, *d, 16).fractionOver, 0.005) << "looking down moves the iris";
    EXPECT_GT(renderer::compareImages(*l, *d, 16).fractionOver, 0.005);

    auto mouthAhead = (*headset)->frame(Camera::Mouth, ahead, 0);
    auto mouthLeft = (*headset)->frame(Camera::Mouth, left, 0);
    ASSERT_TRUE(mouthAhead && mouthLeft);
    EXPECT_EQ(mouthAhead->pixels, mouthLeft->pixels) << "the mouth camera does not see the eyes";
}

} // namespace
} // namespace vkface::synth
