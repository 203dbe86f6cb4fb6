#include "live/latest_frame.hpp"

#include <utility>

namespace vkface::live {

const Clock& systemClock() {
    static const SystemClock clock;
    return clock;
}

void LatestFrame::put(capture::Frame& frame) {
    const std::int64_t now = clock_.nowNs();
    {
        std::lock_guard lock(mutex_);
        ++counts_.arrived;
        if (full_) {
            ++counts_.superseded;
        }
        std::swap(slot_.frame, frame);
        slot_.arrivalNs = now;
        full_ = true;
    }
    ready_.notify_one();
}

bool LatestFrame::waiting() const {
    std::lock_guard lock(mutex_);
    return full_;
}

void LatestFrame::close() {
    {
        std::lock_guard lock(mutex_);
        closed_ = true;
    }
    ready_.notify_all();
}

TakeResult LatestFrame::take(ArrivedFrame& out, std::chrono::milliseconds wait) {
    std::unique_lock lock(mutex_);
    const auto deadline = std::chrono::steady_clock::now() + wait;
    for (;;) {
        if (!ready_.wait_until(lock, deadline, [this] { return full_ || closed_; })) {
            return TakeResult::Timeout;
        }
        if (!full_) {
            return TakeResult::Closed;
        }
        full_ = false;
        if (maxAgeNs_ > 0 && clock_.nowNs() - slot_.arrivalNs > maxAgeNs_) {
            ++counts_.late;
            continue;
        }
        ++counts_.taken;
        std::swap(out, slot_);
        return TakeResult::Frame;
    }
}

bool LatestFrame::takeIfNew(ArrivedFrame& out) {
    std::lock_guard lock(mutex_);
    if (!full_) {
        return false;
    }
    full_ = false;
    ++counts_.taken;
    std::swap(out, slot_);
    return true;
}

void LatestFrame::resetCounts() {
    std::lock_guard lock(mutex_);
    counts_ = {};
    full_ = false;
}

MailboxCounts LatestFrame::counts() const {
    std::lock_guard lock(mutex_);
    return counts_;
}

} // namespace vkface::live
