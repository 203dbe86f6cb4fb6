// The controls a user turns while `vkface run` runs (from the command line at start, from the window's keys
// later): the gate's alpha and beta, output smoothing on or off, and recentering the head. Thread-safe:
// the window's thread writes, the pipeline reads once per frame.
#pragma once

#include "engine/ops/gate.hpp"

#include <atomic>
#include <cstdint>
#include <mutex>

namespace vkface::live {

class Controls {
public:
    explicit Controls(ops::GateControls gate = {}, bool smoothing = false)
        : gate_(gate)
        , smoothing_(smoothing) {}

    void setGate(ops::GateControls gate) {
        std::lock_guard lock(mutex_);
        gate_ = gate;
        ++gateVersion_;
    }
    ops::GateControls gate() const {
        std::lock_guard lock(mutex_);
        return gate_;
    }
    // Changes each time setGate() is called, so the pipeline applies a change once.
    std::uint64_t gateVersion() const {
        std::lock_guard lock(mutex_);
        return gateVersion_;
    }
    void setSmoothing(bool on) { smoothing_.store(on); }
    bool smoothing() const { return smoothing_.load(); }
    void requestRecenter() { recenter_.store(true); }
    // True once per request.
    bool takeRecenter() { return recenter_.exchange(false); }

private:
    mutable std::mutex mutex_;
    ops::GateControls gate_;
    std::uint64_t gateVersion_ = 0;
    std::atomic<bool> smoothing_;
    std::atomic<bool> recenter_{false};
};

} // namespace vkface::live
