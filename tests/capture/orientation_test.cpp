#include "capture/orientation.hpp"

#include <cmath>
#include <gtest/gtest.h>
#include <numbers>
#include <random>

namespace vkface::capture {
namespace {

constexpr double kRate = 500; // Hz, as headset IMUs report (500-1000 Hz)
constexpr double kGravity = 9.80665;
constexpr double kDegree = std::numbers::pi / 180;

// A synthetic IMU on a head moving along a known path: the true orientation is integrated from the body
// angular velocity with fine substeps; the sensor reads it with a constant gyroscope bias and noise.
class SyntheticHead {
public:
    SyntheticHead()
        : noise_(7) {
        truth_ = glm::angleAxis(25 * kDegree, glm::normalize(glm::dvec3(1, 0, 0.5))); // a tilted start
    }

    // Advances by one sample with body angular velocity omega(t) and returns what the sensor reads.
    template <class Omega>
    ImuSample step(Omega omega) {
        constexpr int kSubsteps = 20;
        const double dt = 1 / kRate / kSubsteps;
        glm::dvec3 w(0.0);
        for (int i = 0; i < kSubsteps; ++i) {
            w = omega(t_ + (i + 0.5) * dt);
            if (const double rate = glm::length(w); rate > 0) {
                truth_ = glm::normalize(truth_ * glm::angleAxis(rate * dt, w / rate));
            }
        }
        t_ += 1 / kRate;
        w = omega(t_);
        const glm::dvec3 up = glm::conjugate(truth_) * glm::dvec3(0, kGravity, 0);
        std::normal_distribution<double> gyroNoise(0, 0.004); // rad/s
        std::normal_distribution<double> accelNoise(0, 0.03); // m/s²
        ImuSample s;
        s.timeNs = static_cast<std::int64_t>(std::llround(t_ * 1e9));
        for (int i = 0; i < 3; ++i) {
            s.gyro[i] = static_cast<float>(w[i] + bias_[i] + gyroNoise(noise_));
            s.accel[i] = static_cast<float>(up[i] + accelNoise(noise_));
        }
        return s;
    }

    const glm::dquat& truth() const { return truth_; }
    const glm::dvec3& bias() const { return bias_; }

private:
    std::mt19937 noise_;
    glm::dquat truth_;
    glm::dvec3 bias_{0.012, -0.02, 0.015}; // about 1°/s, a consumer MEMS gyroscope's
    double t_ = 0;
};

glm::dvec3 still(double) {
    return {0, 0, 0};
}

// Head motion: turns and nods of up to about 60°/s, on all three axes.
glm::dvec3 moving(double t) {
    return {0.8 * std::sin(2 * std::numbers::pi * 0.4 * t), 1.1 * std::sin(2 * std::numbers::pi * 0.25 * t + 1),
            0.5 * std::sin(2 * std::numbers::pi * 0.6 * t + 2)};
}

TEST(OrientationFilter, TracksAKnownRotationWithinADegreeAfterTenSecondsOfMotion) {
    SyntheticHead head;
    OrientationFilter filter;
    for (int i = 0; i < 3 * kRate; ++i) { // the headset is put on, then held still a moment
        filter.update(head.step(still));
    }
    EXPECT_TRUE(filter.still());
    double worst = 0;
    for (int i = 0; i < 10 * kRate; ++i) {
        filter.update(head.step(moving));
        EXPECT_FALSE(filter.still() && i > kRate) << "motion taken for stillness at sample " << i;
        if (i > kRate) {
            worst = std::max(worst, angleBetween(filter.uncentered(), head.truth()));
        }
    }
    const double final = angleBetween(filter.uncentered(), head.truth());
    EXPECT_LT(final, 1 * kDegree) << final / kDegree << "°";
    EXPECT_LT(worst, 1 * kDegree) << worst / kDegree << "°";
    for (int i = 0; i < 3; ++i) {
        EXPECT_NEAR(filter.gyroBias()[i], head.bias()[i], 0.002);
    }
}

TEST(OrientationFilter, DriftsLessThanADegreePerMinuteWhileStill) {
    SyntheticHead head;
    OrientationFilter filter;
    for (int i = 0; i < 5 * kRate; ++i) { // moving from the start: the bias is unknown for now
        filter.update(head.step(moving));
    }
    for (int i = 0; i < 10 * kRate; ++i) { // the head comes to rest; the bias is learned, the tilt settles
        filter.update(head.step(still));
    }
    EXPECT_TRUE(filter.still());
    const glm::dquat start = filter.uncentered();
    double drift = 0;
    for (int i = 0; i < 60 * kRate; ++i) {
        filter.update(head.step(still));
        drift = std::max(drift, angleBetween(start, filter.uncentered()));
    }
    EXPECT_LT(drift, 1 * kDegree) << drift / kDegree << "° in a minute";
}

TEST(OrientationFilter, WithoutTheBiasEstimateTheSameDataDrifts) {
    // The check above is not vacuous: with stillness detection off, the bias integrates into the yaw.
    OrientationOptions options;
    options.stillGyroStd = 0;
    SyntheticHead head;
    OrientationFilter filter(options);
    for (int i = 0; i < 2 * kRate; ++i) {
        filter.update(head.step(still));
    }
    const glm::dquat start = filter.uncentered();
    for (int i = 0; i < 60 * kRate; ++i) {
        filter.update(head.step(still));
    }
    EXPECT_GT(angleBetween(start, filter.uncentered()), 30 * kDegree);
}

TEST(OrientationFilter, StartsLevelledByGravity) {
    SyntheticHead head;
    OrientationFilter filter;
    filter.update(head.step(still));
    EXPECT_LT(angleBetween(filter.uncentered(), head.truth()), 2 * kDegree);
}

TEST(OrientationFilter, RecenterZeroesTheHeadingAndKeepsTheTilt) {
    SyntheticHead head;
    OrientationFilter filter;
    for (int i = 0; i < 2 * kRate; ++i) {
        filter.update(head.step(still));
    }
    for (int i = 0; i < 2 * kRate; ++i) { // turn the head 60° to the left
        filter.update(head.step([](double) { return glm::dvec3(0, 30 * kDegree, 0); }));
    }
    for (int i = 0; i < kRate; ++i) {
        filter.update(head.step(still));
    }
    filter.recenter();
    auto heading = [](const glm::dquat& q) {
        const glm::dvec3 forward = q * glm::dvec3(0, 0, 1);
        return std::atan2(forward.x, forward.z);
    };
    const glm::dquat centered = filter.orientation();
    EXPECT_NEAR(heading(centered), 0, 1e-6); // facing straight ahead
    // Gravity still points the same way in the head frame: recentering turns about the vertical only.
    const glm::dvec3 upBefore = glm::conjugate(filter.uncentered()) * glm::dvec3(0, 1, 0);
    const glm::dvec3 upAfter = glm::conjugate(centered) * glm::dvec3(0, 1, 0);
    for (int i = 0; i < 3; ++i) {
        EXPECT_NEAR(upBefore[i], upAfter[i], 1e-9);
    }
    // Later turns are relative to the new centre.
    const double centre = heading(head.truth());
    for (int i = 0; i < kRate; ++i) {
        filter.update(head.step([](double) { return glm::dvec3(0, -20 * kDegree, 0); }));
    }
    EXPECT_NEAR(heading(filter.orientation()) / kDegree, (heading(head.truth()) - centre) / kDegree, 1.0);
    EXPECT_LT(heading(filter.orientation()) / kDegree, -10);
}

// The conventions the filter relies on: a quarter turn about up takes forward (+z) to the subject's left
// (+x), and angleBetween measures the rotation between two orientations whatever their signs.
TEST(Quaternion, RotatesAndComposes) {
    const glm::dquat quarter = glm::angleAxis(std::numbers::pi / 2, glm::dvec3(0, 1, 0));
    const glm::dvec3 v = quarter * glm::dvec3(0, 0, 1);
    EXPECT_NEAR(v.x, 1, 1e-12);
    EXPECT_NEAR(v.z, 0, 1e-12);
    const glm::dquat half = glm::angleAxis(std::numbers::pi, glm::dvec3(0, 1, 0));
    EXPECT_NEAR(angleBetween(quarter * quarter, half), 0, 1e-7);
    EXPECT_NEAR(angleBetween(quarter * quarter, -half), 0, 1e-7);
    EXPECT_NEAR(angleBetween(glm::dquat(1, 0, 0, 0), quarter), std::numbers::pi / 2, 1e-12);
}

} // namespace
} // namespace vkface::capture
