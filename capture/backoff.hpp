// Reconnect timing for a lost device: the first attempt at once, then waits that double up to a ceiling,
// so an unplugged camera costs a few system calls a second rather than a busy loop.
#pragma once

#include "capture/clock.hpp"
#include "core/result.hpp"

#include <algorithm>
#include <cstdint>
#include <string>

namespace vkface::capture {

struct BackoffOptions {
    std::int64_t initialNs = 100'000'000; // 100 ms
    std::int64_t maxNs = 2'000'000'000;   // 2 s
};

class Backoff {
public:
    explicit Backoff(BackoffOptions options = {})
        : options_(options)
        , waitNs_(options.initialNs) {}

    // The device was lost at nowNs: the first attempt is due at once.
    void start(std::int64_t nowNs) {
        waitNs_ = options_.initialNs;
        dueNs_ = nowNs;
    }
    // An attempt at nowNs failed: the next one waits twice as long as the last (up to the ceiling).
    void failed(std::int64_t nowNs) {
        dueNs_ = nowNs + waitNs_;
        waitNs_ = std::min(waitNs_ * 2, options_.maxNs);
    }
    std::int64_t dueNs() const { return dueNs_; }

    // Calls `connect` (returning Result<void>) whenever an attempt is due, sleeping in between, until it
    // succeeds (true; `reconnects` is counted) or deadlineNs passes (false). `problem` keeps the message of
    // the latest failed attempt, and is cleared on success.
    template <class Connect>
    bool retry(std::int64_t deadlineNs, Connect&& connect, std::string& problem, std::uint64_t& reconnects) {
        for (;;) {
            const std::int64_t now = monotonicNs();
            if (now >= dueNs_) {
                Result<void> connected = connect();
                if (connected) {
                    ++reconnects;
                    problem.clear();
                    return true;
                }
                problem = connected.error().message;
                failed(now);
            }
            if (now >= deadlineNs) {
                return false;
            }
            sleepUntilNs(std::min(dueNs_, deadlineNs));
        }
    }

private:
    BackoffOptions options_;
    std::int64_t waitNs_;
    std::int64_t dueNs_ = 0;
};

} // namespace vkface::capture
