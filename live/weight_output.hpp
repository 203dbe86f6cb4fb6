// The stream of weight records the sinks receive: one for each frame run by either camera's step, carrying the
// rig's 57 weights as they stand after it: shapes 0..49 and the neutral flag from the newest mouth step, shapes
// 50..56 from the newest eye step. So the eye's weights leave at the eye camera's rate (60 fps), the mouth's at
// the mouth camera's, each as soon as its own step is done.
//
// The output filter (smoothing, remap) runs per part, on that part's own frame times, so that each shape's
// filter sees its camera's clock. A record's time is the newest capture time among the frames whose results it
// carries (seconds from the first frame run): records' times never decrease, and two share one when a frame
// finishes after a later frame of the other camera (the second is the fuller state of that instant; the CSV
// keeps it in place of the first, sinks.hpp). Before a camera's first frame its part is the rest face (0; the
// mouth neutral).
//
// Thread-safe: the mouth and eye threads call it at once; each record is made and handed on (`offer`, the
// sinks' queues) under one lock, so every sink gets the records in the order of their times.
#pragma once

#include "live/pipeline.hpp"

#include <array>
#include <functional>
#include <mutex>
#include <optional>
#include <span>

namespace vkface::live {

class WeightOutput {
public:
    using Offer = std::function<void(const WeightRecord&)>;
    WeightOutput(OutputFilter filter, Offer offer)
        : filter_(std::move(filter))
        , offer_(std::move(offer)) {}

    struct Sent {
        WeightRecord record;
        bool shaped = false; // the filter changed the weights (beyond clamping them to [0, 1])
    };
    // A mouth step's 57 weights (of which 0..49 are taken) and gate flag, for its frame captured at
    // `captureNs` and handed to the pipeline at `arrivalNs`. Returns the record sent.
    Sent mouth(std::span<const float> weights, bool neutral, std::int64_t captureNs, std::int64_t arrivalNs,
               bool smoothing);
    // An eye step's 7 weights (shapes 50..56).
    Sent eye(std::span<const float, 7> weights, std::int64_t captureNs, std::int64_t arrivalNs, bool smoothing);

    std::uint64_t records() const;

private:
    Sent emit(WeightPart part, std::int64_t captureNs, std::int64_t arrivalNs, bool smoothing, const RigWeights& raw);

    OutputFilter filter_;
    Offer offer_;
    mutable std::mutex mutex_;
    std::optional<std::int64_t> firstNs_;
    std::int64_t newestNs_ = 0;
    RigWeights raw_{};    // the newest unfiltered weights of both parts
    RigWeights shaped_{}; // the newest filtered weights of both parts
    bool partShaped_[2] = {false, false};
    bool neutral_ = true; // before the first mouth frame, the mouth's part is the rest face
    std::uint64_t records_ = 0;
};

} // namespace vkface::live
