// The session clock: CLOCK_MONOTONIC in nanoseconds. V4L2 stamps buffers on this clock
// (V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC), so kernel timestamps and our own readings compare directly.
#pragma once

#include <cstdint>

struct timeval;

namespace vkface::capture {

std::int64_t monotonicNs();
std::int64_t timevalNs(const timeval& tv);
// Sleeps until monotonicNs() >= deadlineNs (returns at once when it has passed).
void sleepUntilNs(std::int64_t deadlineNs);

// The session clock as an object, for what paces itself by it (replay): a test hands in a fake that is read
// and advanced by the test, so it can check exactly when things were due without waiting for them.
class Clock {
public:
    virtual ~Clock() = default;
    virtual std::int64_t nowNs() = 0;
    virtual void sleepUntilNs(std::int64_t deadlineNs) = 0;
};
// monotonicNs() and sleepUntilNs(); shared and thread-safe.
Clock& monotonicClock();

constexpr std::int64_t kNsPerMs = 1'000'000;
constexpr std::int64_t kNsPerSecond = 1'000'000'000;

} // namespace vkface::capture
