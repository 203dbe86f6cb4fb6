#include "capture/orientation.hpp"

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <numbers>

namespace vkface::capture {

namespace {

constexpr double kGravity = 9.80665;
constexpr glm::dvec3 kUp{0, 1, 0};

glm::dvec3 toVec(const std::array<float, 3>& v) {
    return {v[0], v[1], v[2]};
}

// The rotation by |v| radians about v (none for v = 0): how an angular velocity times a time step turns.
glm::dquat rotationBy(const glm::dvec3& v) {
    const double angle = glm::length(v);
    return angle == 0 ? glm::dquat(1, 0, 0, 0) : glm::angleAxis(angle, v / angle);
}

// The smallest rotation taking unit vector `from` to unit vector `to`.
glm::dquat between(const glm::dvec3& from, const glm::dvec3& to) {
    const glm::dvec3 axis = glm::cross(from, to);
    const double c = std::clamp(glm::dot(from, to), -1.0, 1.0);
    if (glm::length(axis) < 1e-9) {
        return c > 0 ? glm::dquat(1, 0, 0, 0) : glm::angleAxis(std::numbers::pi, glm::dvec3(1, 0, 0));
    }
    return glm::angleAxis(std::acos(c), glm::normalize(axis));
}

} // namespace

double angleBetween(const glm::dquat& a, const glm::dquat& b) {
    const glm::dquat d = glm::normalize(glm::conjugate(a) * b);
    return 2 * std::acos(std::clamp(std::abs(d.w), 0.0, 1.0));
}

OrientationFilter::OrientationFilter(OrientationOptions options)
    : options_(options) {}

void OrientationFilter::reset() {
    *this = OrientationFilter(options_);
}

void OrientationFilter::updateStillness(const glm::dvec3& gyro, const glm::dvec3& accel, double dt) {
    const double k = std::min(1.0, dt / options_.windowSeconds);
    gyroMean_ += k * (gyro - gyroMean_);
    accelMean_ += k * (accel - accelMean_);
    const glm::dvec3 gyroOff = gyro - gyroMean_;
    const glm::dvec3 accelOff = accel - accelMean_;
    gyroVariance_ += k * (glm::dot(gyroOff, gyroOff) - gyroVariance_);
    accelVariance_ += k * (glm::dot(accelOff, accelOff) - accelVariance_);
    const glm::dvec3 rate = gyro - bias_;
    const bool quiet = std::sqrt(gyroVariance_) < options_.stillGyroStd &&
                       std::sqrt(accelVariance_) < options_.stillAccelStd &&
                       glm::length(rate) < options_.stillGyroRate && std::abs(glm::length(accel) - kGravity) < 1.0;
    if (!quiet) {
        stillForSeconds_ = 0;
        spellSamples_ = 0;
        spellGyroSum_ = glm::dvec3(0.0);
        spellDrift_ = glm::dvec3(0.0);
        spellConfirmed_ = false;
        return;
    }
    stillForSeconds_ += dt;
    spellSamples_ += 1;
    spellGyroSum_ += gyro;
    spellDrift_ += rate * dt;
    if (!still()) {
        return;
    }
    if (!spellConfirmed_) {
        // The head has been still since the spell began: whatever the gyroscope integrated since then was
        // bias. Learn it from the whole spell, and undo the drift it caused.
        spellConfirmed_ = true;
        const double weight = biasLearned_ ? std::min(1.0, stillForSeconds_ / options_.biasTimeConstant) : 1.0;
        bias_ += weight * (spellGyroSum_ / spellSamples_ - bias_);
        q_ = glm::normalize(q_ * rotationBy(-spellDrift_));
        biasLearned_ = true;
        return;
    }
    // Still for longer: a running mean over the spell, with a memory of biasTimeConstant at most, so the
    // estimate settles quickly and then follows the bias's slow change with temperature.
    const double weight = std::max(1.0 / spellSamples_, dt / options_.biasTimeConstant);
    bias_ += weight * (gyro - bias_);
}

glm::dquat OrientationFilter::update(const ImuSample& sample) {
    const glm::dvec3 gyro = toVec(sample.gyro);
    const glm::dvec3 accel = toVec(sample.accel);
    const double accelNorm = glm::length(accel);
    if (!lastTimeNs_) {
        lastTimeNs_ = sample.timeNs;
        gyroMean_ = gyro;
        accelMean_ = accel;
        if (accelNorm > 0) {
            q_ = between(accel / accelNorm, kUp); // head-frame gravity reaction onto world up
        }
        return orientation();
    }
    const double dt = static_cast<double>(sample.timeNs - *lastTimeNs_) * 1e-9;
    lastTimeNs_ = sample.timeNs;
    if (dt <= 0 || dt > 0.5) {
        return orientation();
    }
    elapsed_ += dt;
    updateStillness(gyro, accel, dt);

    glm::dvec3 omega = gyro - bias_;
    // Near free fall, or under strong acceleration, the accelerometer says little about gravity.
    if (accelNorm > 0.5 * kGravity && accelNorm < 1.5 * kGravity) {
        const glm::dvec3 measured = accel / accelNorm;
        const glm::dvec3 estimated = glm::conjugate(q_) * kUp;
        const double gain = elapsed_ < options_.startSeconds ? options_.startGain : options_.gain;
        omega += gain * glm::cross(measured, estimated);
    }
    q_ = glm::normalize(q_ * rotationBy(omega * dt));
    return orientation();
}

void OrientationFilter::recenter() {
    const glm::dvec3 forward = q_ * glm::dvec3(0, 0, 1);
    double yaw = 0;
    if (std::hypot(forward.x, forward.z) > 0.1) {
        yaw = std::atan2(forward.x, forward.z);
    } else {
        // Looking straight up or down: the top of the head points along the heading (or against it).
        const glm::dvec3 top = q_ * kUp;
        const double sign = forward.y > 0 ? -1 : 1;
        yaw = std::atan2(sign * top.x, sign * top.z);
    }
    heading_ = glm::angleAxis(-yaw, kUp);
}

} // namespace vkface::capture
