// The clock the live pipeline reads: when a frame arrived, how old it is when inference comes to it, how long
// each stage took. Production uses the session clock (capture/clock.hpp, CLOCK_MONOTONIC); tests inject a
// ManualClock so that late-frame rules are checked without reading the wall clock.
#pragma once

#include "capture/clock.hpp"

#include <atomic>
#include <cstdint>

namespace vkface::live {

class Clock {
public:
    virtual ~Clock() = default;
    virtual std::int64_t nowNs() const = 0;
};

class SystemClock final : public Clock {
public:
    std::int64_t nowNs() const override { return capture::monotonicNs(); }
};

// A clock that moves only when told to. Thread-safe.
class ManualClock final : public Clock {
public:
    explicit ManualClock(std::int64_t startNs = 0)
        : now_(startNs) {}
    std::int64_t nowNs() const override { return now_.load(); }
    void set(std::int64_t ns) { now_.store(ns); }
    void advance(std::int64_t ns) { now_.fetch_add(ns); }

private:
    std::atomic<std::int64_t> now_;
};

// The process's system clock.
const Clock& systemClock();

} // namespace vkface::live
