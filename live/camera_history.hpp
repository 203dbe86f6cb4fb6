// When a camera's ring of past frames must start again. The model's I^(t-k) is the frame k steps back, which
// stands for the face k frame periods ago only while the camera's frames keep coming. After the camera was
// lost (a Gap from its source: unplugged and back, or a recording's hole), or after more than k periods
// without a frame from it (a stall, a clock that jumped), the ring holds a face from before the break, and
// the first frame after it starts the history afresh (face::FaceModel::resetHistory).
//
// The breaks are found where the frames arrive (the camera's thread), not between the frames inference runs:
// frames the pipeline drops when it is slow are not the camera's gaps. Thread-safe: one thread reports
// arrivals, one (the camera's inference) asks.
#pragma once

#include <atomic>
#include <cstdint>
#include <limits>

namespace vkface::live {

class CameraHistory {
public:
    // `frameOffset`: the model's k; `fps`: the camera's rate. Until set, only gaps are breaks.
    void configure(std::uint32_t frameOffset, double fps) {
        maxHoleNs_ = std::int64_t((double(frameOffset) + 0.5) * 1e9 / fps);
    }
    // The camera's thread: a frame captured at `timeNs` arrived; lost(): its source had a gap.
    void arrived(std::int64_t timeNs) {
        const std::int64_t max = maxHoleNs_.load();
        const bool hole = haveLast_ && (timeNs < lastNs_ || (max > 0 && timeNs - lastNs_ > max));
        if (hole || gapPending_) {
            breakNs_.store(timeNs);
        }
        gapPending_ = false;
        haveLast_ = true;
        lastNs_ = timeNs;
    }
    void lost() { gapPending_ = true; }

    // Inference, before running the frame captured at `timeNs`: whether it is the first after a break, so
    // that it must start the history afresh. The first frame run starts it anyway.
    bool startsAfresh(std::int64_t timeNs) {
        const std::int64_t b = breakNs_.load();
        const bool pending = b != handledNs_ && b <= timeNs;
        if (pending) {
            handledNs_ = b;
        }
        const bool reset = pending && started_;
        started_ = true;
        resets_ += reset ? 1 : 0;
        return reset;
    }
    // A new model: its next frame starts the history, whatever came before.
    void restart() {
        started_ = false;
        handledNs_ = breakNs_.load();
    }
    std::uint64_t resets() const { return resets_.load(); }

private:
    static constexpr std::int64_t kNone = std::numeric_limits<std::int64_t>::min();
    std::atomic<std::int64_t> maxHoleNs_{0};
    // The arrivals' side.
    bool haveLast_ = false;
    bool gapPending_ = false;
    std::int64_t lastNs_ = 0;
    std::atomic<std::int64_t> breakNs_{kNone}; // the capture time of the first frame after the latest break
    // Inference's side.
    std::int64_t handledNs_ = kNone;
    bool started_ = false;
    std::atomic<std::uint64_t> resets_{0};
};

} // namespace vkface::live
