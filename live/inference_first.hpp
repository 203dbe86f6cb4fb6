// Who goes first on the device: its queue runs one submission at a time, in the order they came (lavapipe has
// one queue), so the mouth step, the eye step and the render take turns. Left to arrival order, a render (the
// longest stage) submitted just before an eye frame makes that frame wait for all of it, and once the device is
// saturated each of the three threads gets one submission a round: the eye, the cheapest stage at twice the
// others' rate, runs no more often than the render and drops half its frames. So inference goes first: each
// step holds a Step while it runs, and the render takes its turn only when no step runs and no frame waits for
// one (or after `maxWait`, so that it still draws when inference alone fills the device).
//
// Thread-safe: the inference threads hold Steps, the render thread waits.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>

namespace vkface::live {

class InferenceFirst {
public:
    class Step {
    public:
        explicit Step(InferenceFirst& turns)
            : turns_(turns) {
            std::lock_guard lock(turns_.mutex_);
            ++turns_.running_;
        }
        ~Step() {
            {
                std::lock_guard lock(turns_.mutex_);
                --turns_.running_;
            }
            turns_.changed_.notify_all();
        }
        Step(const Step&) = delete;
        Step& operator=(const Step&) = delete;

    private:
        InferenceFirst& turns_;
    };

    // Waits until no Step is held and `framesWaiting()` is false (frames in the cameras' mailboxes, which
    // their threads are about to take), or until `maxWait` passed. True when the turn came before then.
    bool awaitTurn(std::chrono::nanoseconds maxWait, const std::function<bool()>& framesWaiting);

    std::uint64_t waits() const;    // turns the render waited for
    std::uint64_t timeouts() const; // turns it took after maxWait, with inference still pending

private:
    mutable std::mutex mutex_;
    std::condition_variable changed_;
    int running_ = 0;
    std::uint64_t waits_ = 0, timeouts_ = 0;
};

} // namespace vkface::live
