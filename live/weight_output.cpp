#include "live/weight_output.hpp"

#include <algorithm>

namespace vkface::live {

namespace {

constexpr std::size_t kEyeFirst = 50;

} // namespace

WeightOutput::Sent WeightOutput::mouth(std::span<const float> weights, bool neutral, std::int64_t captureNs,
                                       std::int64_t arrivalNs, bool smoothing) {
    VKFACE_CHECK(weights.size() == rig::kShapeCount);
    std::lock_guard lock(mutex_);
    RigWeights raw = raw_;
    std::copy_n(weights.begin(), kEyeFirst, raw.begin());
    neutral_ = neutral;
    return emit(WeightPart::Mouth, captureNs, arrivalNs, smoothing, raw);
}

WeightOutput::Sent WeightOutput::eye(std::span<const float, 7> weights, std::int64_t captureNs, std::int64_t arrivalNs,
                                     bool smoothing) {
    std::lock_guard lock(mutex_);
    RigWeights raw = raw_;
    std::copy(weights.begin(), weights.end(), raw.begin() + kEyeFirst);
    return emit(WeightPart::Eye, captureNs, arrivalNs, smoothing, raw);
}

WeightOutput::Sent WeightOutput::emit(WeightPart part, std::int64_t captureNs, std::int64_t arrivalNs, bool smoothing,
                                      const RigWeights& raw) {
    if (!firstNs_) {
        firstNs_ = captureNs;
        newestNs_ = captureNs;
    }
    raw_ = raw;
    // The rig's weights are in [0, 1] (the labels format, the senders); an untrained network's are not.
    RigWeights clamped, filtered;
    std::transform(raw.begin(), raw.end(), clamped.begin(), [](float w) { return std::clamp(w, 0.0f, 1.0f); });
    filtered = clamped;
    if (filter_) {
        filter_(filtered, double(captureNs - *firstNs_) * 1e-9, smoothing, part);
    }
    const std::size_t first = part == WeightPart::Mouth ? 0 : kEyeFirst;
    const std::size_t end = part == WeightPart::Mouth ? kEyeFirst : rig::kShapeCount;
    bool shaped = false;
    for (std::size_t i = first; i < end; ++i) {
        shaped = shaped || filtered[i] != clamped[i];
        shaped_[i] = filtered[i];
    }
    partShaped_[part == WeightPart::Mouth ? 0 : 1] = shaped;
    newestNs_ = std::max(newestNs_, captureNs);

    WeightRecord record;
    record.frame = records_++;
    record.part = part;
    record.time = double(newestNs_ - *firstNs_) * 1e-9;
    record.arrivalNs = arrivalNs;
    record.weights = shaped_;
    record.neutral = neutral_;
    if (offer_) {
        offer_(record);
    }
    return {record, partShaped_[0] || partShaped_[1]};
}

std::uint64_t WeightOutput::records() const {
    std::lock_guard lock(mutex_);
    return records_;
}

} // namespace vkface::live
