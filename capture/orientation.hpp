// Head orientation from the IMU: a Mahony complementary filter (the gyroscope integrated, the tilt pulled
// towards the accelerometer's gravity), gyroscope bias learned while the head is still, and recentering.
//
// Frames: the head frame of ImuSample (x the subject's left, y up, z forward); the world frame has +Y up and,
// until recenter(), the heading of the first sample. The orientation is the rotation taking head-frame
// vectors to world-frame ones. Yaw has no absolute reference (no magnetometer): it is held by integrating
// the bias-corrected gyroscope, and the stillness-based bias estimate is what keeps it from drifting. A
// rotation so slow and steady that the gyroscope looks still (below about 0.1 rad/s with almost no
// variation) is indistinguishable from bias and is absorbed into it.
//
// Not thread-safe.
#pragma once

#include "capture/source.hpp"

#include <cstdint>
#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>
#include <optional>

namespace vkface::capture {

// Rotations are GLM's double-precision quaternions: `q * v` rotates v, `a * b` applies b first.

// The angle of the rotation from a to b, in radians (0 to pi).
double angleBetween(const glm::dquat& a, const glm::dquat& b);

struct OrientationOptions {
    double gain = 0.5;     // 1/s: how fast the accelerometer pulls the tilt back to gravity
    double startGain = 10; // the same during the first startSeconds, so the first tilt settles fast
    double startSeconds = 1;
    double stillGyroStd = 0.02;  // rad/s: the gyroscope varies less than this while the head is still
    double stillGyroRate = 0.1;  // rad/s: and reads within this of its bias
    double stillAccelStd = 0.2;  // m/s²
    double stillSeconds = 0.5;   // how long the head must be still before the bias is learned from the
                                 // spell (and the drift during it undone)
    double biasTimeConstant = 2; // s: the bias estimate's memory in a long still spell
    double windowSeconds = 0.2;  // s: the time constant of the stillness statistics
};

class OrientationFilter {
public:
    explicit OrientationFilter(OrientationOptions options = {});

    // Feeds one sample (in time order) and returns orientation(). The first sample sets the tilt from
    // gravity; a step back in time or a pause of over half a second is not integrated across.
    glm::dquat update(const ImuSample& sample);

    glm::dquat orientation() const { return glm::normalize(heading_ * q_); } // recentered
    glm::dquat uncentered() const { return q_; }
    // The current heading becomes straight ahead: the yaw about world up is zeroed; tilt stays relative to
    // gravity.
    void recenter();
    void reset();

    glm::dvec3 gyroBias() const { return bias_; }
    bool still() const { return stillForSeconds_ >= options_.stillSeconds; }
    bool initialized() const { return lastTimeNs_.has_value(); }

private:
    void updateStillness(const glm::dvec3& gyro, const glm::dvec3& accel, double dt);

    OrientationOptions options_;
    glm::dquat q_{1, 0, 0, 0}; // (w, x, y, z): no rotation
    glm::dquat heading_{1, 0, 0, 0};
    glm::dvec3 bias_{0.0};
    std::optional<std::int64_t> lastTimeNs_;
    double elapsed_ = 0;
    // Stillness statistics: moving means and variances of the gyroscope and accelerometer.
    glm::dvec3 gyroMean_{0.0};
    glm::dvec3 accelMean_{0.0};
    double gyroVariance_ = 0;
    double accelVariance_ = 0;
    // The current still spell: how long, its samples, their gyroscope sum, and the rotation the gyroscope
    // integrated during it (drift, since the head did not move).
    double stillForSeconds_ = 0;
    double spellSamples_ = 0;
    glm::dvec3 spellGyroSum_{0.0};
    glm::dvec3 spellDrift_{0.0};
    bool spellConfirmed_ = false;
    bool biasLearned_ = false;
};

} // namespace vkface::capture
