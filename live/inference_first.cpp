#include "live/inference_first.hpp"

#include <algorithm>

namespace vkface::live {

bool InferenceFirst::awaitTurn(std::chrono::nanoseconds maxWait, const std::function<bool()>& framesWaiting) {
    const auto deadline = std::chrono::steady_clock::now() + maxWait;
    std::unique_lock lock(mutex_);
    bool waited = false;
    for (;;) {
        if (running_ == 0 && !(framesWaiting && framesWaiting())) {
            return true;
        }
        if (!waited) {
            waited = true;
            ++waits_;
        }
        // A step's end notifies; a frame taken by its idle thread becomes a running step within microseconds, so
        // waking each millisecond to look again costs little and only while inference is pending.
        const auto next = std::min(deadline, std::chrono::steady_clock::now() + std::chrono::milliseconds(1));
        changed_.wait_until(lock, next);
        if (std::chrono::steady_clock::now() >= deadline) {
            ++timeouts_;
            return false;
        }
    }
}

std::uint64_t InferenceFirst::waits() const {
    std::lock_guard lock(mutex_);
    return waits_;
}

std::uint64_t InferenceFirst::timeouts() const {
    std::lock_guard lock(mutex_);
    return timeouts_;
}

} // namespace vkface::live
