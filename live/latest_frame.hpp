// A mailbox of one camera frame between the camera's thread and inference: the newest frame wins. A frame
// that a newer one replaces before inference took it is dropped (superseded), and so is a frame older than
// its stream's period when inference comes to it (late): frames are never queued, so latency never grows.
//
// Frames are swapped in and out, so their pixel storage is reused and never copied. Thread-safe: one
// producer and one consumer.
#pragma once

#include "capture/source.hpp"
#include "live/clock.hpp"

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>

namespace vkface::live {

struct ArrivedFrame {
    capture::Frame frame;
    std::int64_t arrivalNs = 0; // when the camera's thread received it (the pipeline's clock)
};

struct MailboxCounts {
    std::uint64_t arrived = 0;
    std::uint64_t taken = 0;
    std::uint64_t superseded = 0; // replaced by a newer frame before inference took it
    std::uint64_t late = 0;       // older than the allowed age when inference came to it
    std::uint64_t dropped() const { return superseded + late; }
};

enum class TakeResult { Frame, Timeout, Closed };

class LatestFrame {
public:
    // `maxAgeNs`: a frame older than this when taken is dropped as late (0: no limit).
    LatestFrame(const Clock& clock, std::int64_t maxAgeNs)
        : clock_(clock)
        , maxAgeNs_(maxAgeNs) {}

    // Hands a frame over (stamped with its arrival now); `frame` gets back an old buffer to fill next.
    void put(capture::Frame& frame);
    // No more frames will come; a waiting take() returns Closed once the slot is empty.
    void close();

    // Waits up to `wait` for a frame that is not late. On Frame, `out` holds it (its old buffer goes back to
    // the slot for reuse).
    TakeResult take(ArrivedFrame& out, std::chrono::milliseconds wait);
    // The newest frame if one came since the last take, without waiting; late frames are not dropped here
    // (the eye frame goes with whatever mouth frame inference runs).
    bool takeIfNew(ArrivedFrame& out);

    // Whether a frame is in the slot, not yet taken.
    bool waiting() const;
    MailboxCounts counts() const;
    // Starts the counts afresh (after the pipeline's warm-up) and empties the slot.
    void resetCounts();

private:
    const Clock& clock_;
    std::int64_t maxAgeNs_;
    mutable std::mutex mutex_;
    std::condition_variable ready_;
    ArrivedFrame slot_;
    bool full_ = false;
    bool closed_ = false;
    MailboxCounts counts_;
};

} // namespace vkface::live
