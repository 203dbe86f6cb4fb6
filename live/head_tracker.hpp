// The head's rotation for the renderer: from the IMU's orientation filter (capture/orientation.hpp) when the
// source has an IMU, else the source's known head (the synthetic user), else still; with recentering.
// Thread-safe: the IMU's thread feeds it, inference reads it.
#pragma once

#include "capture/orientation.hpp"
#include "live/sources.hpp"

#include <glm/gtc/quaternion.hpp>

#include <cstdint>
#include <mutex>

namespace vkface::live {

inline glm::quat toFloat(const glm::dquat& q) {
    return glm::quat(q);
}

class HeadTracker {
public:
    void update(const capture::ImuSample& s) {
        std::lock_guard lock(mutex_);
        filter_.update(s);
        fromImu_ = true;
        ++samples_;
    }
    // The rotation at a capture time; `recenter` makes the current heading straight ahead first.
    glm::quat at(const LiveSources& sources, std::int64_t timeNs, bool recenter) {
        std::lock_guard lock(mutex_);
        if (fromImu_) {
            if (recenter) {
                filter_.recenter();
            }
            return toFloat(filter_.orientation());
        }
        std::optional<glm::dquat> known = sources.head ? sources.head(timeNs) : std::nullopt;
        if (!known) {
            return glm::quat(1, 0, 0, 0);
        }
        if (recenter) {
            offset_ = glm::conjugate(*known);
        }
        return toFloat(glm::normalize(offset_ * *known));
    }
    std::uint64_t samples() const {
        std::lock_guard lock(mutex_);
        return samples_;
    }

private:
    mutable std::mutex mutex_;
    capture::OrientationFilter filter_;
    glm::dquat offset_{1, 0, 0, 0};
    bool fromImu_ = false;
    std::uint64_t samples_ = 0;
};

} // namespace vkface::live
