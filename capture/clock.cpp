#include "capture/clock.hpp"

#include <cerrno>
#include <ctime>
#include <sys/time.h>

namespace vkface::capture {

std::int64_t monotonicNs() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * kNsPerSecond + ts.tv_nsec;
}

std::int64_t timevalNs(const timeval& tv) {
    return static_cast<std::int64_t>(tv.tv_sec) * kNsPerSecond + static_cast<std::int64_t>(tv.tv_usec) * 1000;
}

void sleepUntilNs(std::int64_t deadlineNs) {
    if (deadlineNs <= monotonicNs()) {
        return;
    }
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(deadlineNs / kNsPerSecond);
    ts.tv_nsec = static_cast<long>(deadlineNs % kNsPerSecond);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
}

Clock& monotonicClock() {
    class Monotonic final : public Clock {
    public:
        std::int64_t nowNs() override { return monotonicNs(); }
        void sleepUntilNs(std::int64_t deadlineNs) override { capture::sleepUntilNs(deadlineNs); }
    };
    static Monotonic clock;
    return clock;
}

} // namespace vkface::capture
