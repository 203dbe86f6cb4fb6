#include "capture/orientation.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace vkface::capture {

namespace {

constexpr double kGravity = 9.80665;
constexpr Vec3 kUp{0, 1, 0};

Vec3 cross(const Vec3& a, const Vec3& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Vec3& a, const Vec3& b) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
double norm(const Vec3& a) {
    return std::sqrt(dot(a, a));
}
Vec3 toVec(const std::array<float, 3>& v) {
    return {v[0], v[1], v[2]};
}

// The smallest rotation taking unit vector `from` to unit vector `to`.
Quaternion between(const Vec3& from, const Vec3& to) {
    const Vec3 axis = cross(from, to);
    const double c = std::clamp(dot(from, to), -1.0, 1.0);
    if (norm(axis) < 1e-9) {
        return c > 0 ? Quaternion{} : Quaternion::fromAxisAngle({1, 0, 0}, std::numbers::pi);
    }
    return Quaternion::fromAxisAngle(axis, std::acos(c));
}

} // namespace

Quaternion Quaternion::fromAxisAngle(const Vec3& axis, double radians) {
    const double n = norm(axis);
    if (n == 0) {
        return {};
    }
    const double s = std::sin(radians / 2) / n;
    return {std::cos(radians / 2), axis[0] * s, axis[1] * s, axis[2] * s};
}

Quaternion Quaternion::operator*(const Quaternion& o) const {
    return {w * o.w - x * o.x - y * o.y - z * o.z, w * o.x + x * o.w + y * o.z - z * o.y,
            w * o.y - x * o.z + y * o.w + z * o.x, w * o.z + x * o.y - y * o.x + z * o.w};
}

Quaternion Quaternion::normalized() const {
    const double n = std::sqrt(w * w + x * x + y * y + z * z);
    return n == 0 ? Quaternion{} : Quaternion{w / n, x / n, y / n, z / n};
}

Vec3 Quaternion::rotate(const Vec3& v) const {
    const Quaternion r = *this * Quaternion{0, v[0], v[1], v[2]} * conjugate();
    return {r.x, r.y, r.z};
}

double angleBetween(const Quaternion& a, const Quaternion& b) {
    const Quaternion d = (a.conjugate() * b).normalized();
    return 2 * std::acos(std::clamp(std::abs(d.w), 0.0, 1.0));
}

OrientationFilter::OrientationFilter(OrientationOptions options)
    : options_(options) {}

void OrientationFilter::reset() {
    *this = OrientationFilter(options_);
}

void OrientationFilter::updateStillness(const Vec3& gyro, const Vec3& accel, double dt) {
    const double k = std::min(1.0, dt / options_.windowSeconds);
    double gyroSpread = 0;
    double accelSpread = 0;
    for (int i = 0; i < 3; ++i) {
        gyroMean_[i] += k * (gyro[i] - gyroMean_[i]);
        accelMean_[i] += k * (accel[i] - accelMean_[i]);
        gyroSpread += (gyro[i] - gyroMean_[i]) * (gyro[i] - gyroMean_[i]);
        accelSpread += (accel[i] - accelMean_[i]) * (accel[i] - accelMean_[i]);
    }
    gyroVariance_ += k * (gyroSpread - gyroVariance_);
    accelVariance_ += k * (accelSpread - accelVariance_);
    Vec3 rate{};
    for (int i = 0; i < 3; ++i) {
        rate[i] = gyro[i] - bias_[i];
    }
    const bool quiet = std::sqrt(gyroVariance_) < options_.stillGyroStd &&
                       std::sqrt(accelVariance_) < options_.stillAccelStd && norm(rate) < options_.stillGyroRate &&
                       std::abs(norm(accel) - kGravity) < 1.0;
    if (!quiet) {
        stillForSeconds_ = 0;
        spellSamples_ = 0;
        spellGyroSum_ = {};
        spellDrift_ = {};
        spellConfirmed_ = false;
        return;
    }
    stillForSeconds_ += dt;
    spellSamples_ += 1;
    for (int i = 0; i < 3; ++i) {
        spellGyroSum_[i] += gyro[i];
        spellDrift_[i] += rate[i] * dt;
    }
    if (!still()) {
        return;
    }
    if (!spellConfirmed_) {
        // The head has been still since the spell began: whatever the gyroscope integrated since then was
        // bias. Learn it from the whole spell, and undo the drift it caused.
        spellConfirmed_ = true;
        const double weight = biasLearned_ ? std::min(1.0, stillForSeconds_ / options_.biasTimeConstant) : 1.0;
        for (int i = 0; i < 3; ++i) {
            bias_[i] += weight * (spellGyroSum_[i] / spellSamples_ - bias_[i]);
        }
        const Vec3 undo{-spellDrift_[0], -spellDrift_[1], -spellDrift_[2]};
        q_ = (q_ * Quaternion::fromAxisAngle(undo, norm(undo))).normalized();
        biasLearned_ = true;
        return;
    }
    // Still for longer: a running mean over the spell, with a memory of biasTimeConstant at most, so the
    // estimate settles quickly and then follows the bias's slow change with temperature.
    const double weight = std::max(1.0 / spellSamples_, dt / options_.biasTimeConstant);
    for (int i = 0; i < 3; ++i) {
        bias_[i] += weight * (gyro[i] - bias_[i]);
    }
}

Quaternion OrientationFilter::update(const ImuSample& sample) {
    const Vec3 gyro = toVec(sample.gyro);
    const Vec3 accel = toVec(sample.accel);
    const double accelNorm = norm(accel);
    if (!lastTimeNs_) {
        lastTimeNs_ = sample.timeNs;
        gyroMean_ = gyro;
        accelMean_ = accel;
        if (accelNorm > 0) {
            const Vec3 a{accel[0] / accelNorm, accel[1] / accelNorm, accel[2] / accelNorm};
            q_ = between(a, kUp); // head-frame gravity reaction onto world up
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

    Vec3 omega{gyro[0] - bias_[0], gyro[1] - bias_[1], gyro[2] - bias_[2]};
    // Near free fall, or under strong acceleration, the accelerometer says little about gravity.
    if (accelNorm > 0.5 * kGravity && accelNorm < 1.5 * kGravity) {
        const Vec3 measured{accel[0] / accelNorm, accel[1] / accelNorm, accel[2] / accelNorm};
        const Vec3 estimated = q_.conjugate().rotate(kUp);
        const Vec3 error = cross(measured, estimated);
        const double gain = elapsed_ < options_.startSeconds ? options_.startGain : options_.gain;
        for (int i = 0; i < 3; ++i) {
            omega[i] += gain * error[i];
        }
    }
    const double angle = norm(omega) * dt;
    q_ = (q_ * Quaternion::fromAxisAngle(omega, angle)).normalized();
    return orientation();
}

void OrientationFilter::recenter() {
    const Vec3 forward = q_.rotate({0, 0, 1});
    double yaw = 0;
    if (std::hypot(forward[0], forward[2]) > 0.1) {
        yaw = std::atan2(forward[0], forward[2]);
    } else {
        // Looking straight up or down: the top of the head points along the heading (or against it).
        const Vec3 top = q_.rotate(kUp);
        const double sign = forward[1] > 0 ? -1 : 1;
        yaw = std::atan2(sign * top[0], sign * top[2]);
    }
    heading_ = Quaternion::fromAxisAngle(kUp, -yaw);
}

} // namespace vkface::capture
