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

constexpr std::int64_t kNsPerMs = 1'000'000;
constexpr std::int64_t kNsPerSecond = 1'000'000'000;

} // namespace vkface::capture
