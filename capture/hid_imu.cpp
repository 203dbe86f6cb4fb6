#include "capture/hid_imu.hpp"

#include "capture/clock.hpp"

#include <algorithm>
#include <array>
#include <fmt/format.h>

namespace vkface::capture {

namespace {

constexpr std::int64_t kClockRelaxNs = 1000;
constexpr std::size_t kMaxReportBytes = 256;

} // namespace

Result<std::unique_ptr<HidImu>> HidImu::open(HidApi& api, HidImuOptions options) {
    VKFACE_ASSIGN(HidSelector selector, parseHidSelector(options.device));
    VKFACE_ASSIGN(HidDeviceInfo info, findHidDevice(api, selector));
    ImuReportLayout layout = options.layout ? *options.layout : imuLayoutFor(info.vendorId, info.productId);
    std::unique_ptr<HidImu> imu(new HidImu(api, std::move(options), std::move(selector), info, std::move(layout)));
    VKFACE_ASSIGN(imu->device_, api.open(info.path));
    return imu;
}

HidImu::HidImu(HidApi& api, HidImuOptions options, HidSelector selector, HidDeviceInfo info, ImuReportLayout layout)
    : api_(api)
    , options_(std::move(options))
    , selector_(std::move(selector))
    , info_(std::move(info))
    , parser_(std::move(layout))
    , backoff_(options_.reconnect) {}

Result<void> HidImu::reopen() {
    HidSelector selector = selector_;
    if (selector.path.empty()) {
        selector.vendorId = info_.vendorId;
        selector.productId = info_.productId;
    }
    VKFACE_ASSIGN(HidDeviceInfo info, findHidDevice(api_, selector));
    VKFACE_ASSIGN(device_, api_.open(info.path));
    info_ = std::move(info);
    parser_ = ImuReportParser(parser_.layout()); // a new device session restarts its counters and clock
    clockOffsetNs_.reset();
    return {};
}

void HidImu::stamp(std::vector<ParsedImuSample>& parsed, std::int64_t hostNs) {
    if (parsed.empty()) {
        return;
    }
    const ImuReportLayout& layout = parser_.layout();
    auto deviceNs = [&](const ParsedImuSample& p) {
        return static_cast<std::int64_t>(static_cast<double>(*p.ticks) *
                                         (static_cast<double>(kNsPerSecond) / layout.ticksPerSecond));
    };
    if (parsed.back().ticks) {
        // The newest sample of the report was taken at or before the moment the report was read.
        const std::int64_t offset = hostNs - deviceNs(parsed.back());
        clockOffsetNs_ = clockOffsetNs_ ? std::min(offset, *clockOffsetNs_ + kClockRelaxNs) : offset;
    }
    const std::int64_t spacingNs = static_cast<std::int64_t>(kNsPerSecond / std::max(layout.sampleRateHz, 1.0));
    for (std::size_t i = 0; i < parsed.size(); ++i) {
        const ParsedImuSample& p = parsed[i];
        std::int64_t timeNs = p.ticks && clockOffsetNs_
                                  ? deviceNs(p) + *clockOffsetNs_
                                  : hostNs - static_cast<std::int64_t>(parsed.size() - 1 - i) * spacingNs;
        // Times never run backwards, even while the clock offset settles.
        timeNs = std::max(timeNs, lastTimeNs_ + 1);
        lastTimeNs_ = timeNs;
        pending_.push_back({timeNs, p.gyro, p.accel});
    }
}

Result<SourceEvent> HidImu::next(ImuSample& sample) {
    const std::int64_t deadline = monotonicNs() + options_.waitMs * kNsPerMs;
    std::array<std::uint8_t, kMaxReportBytes> report{};
    for (;;) {
        if (!pending_.empty()) {
            sample = pending_.front();
            pending_.pop_front();
            ++stats_.delivered;
            return SourceEvent::Frame;
        }
        if (!device_ && !backoff_.retry(
                            deadline, [this] { return reopen(); }, lastProblem_, stats_.reconnects)) {
            return SourceEvent::Idle;
        }
        const std::int64_t now = monotonicNs();
        if (now >= deadline) {
            return SourceEvent::Idle;
        }
        const int timeoutMs = static_cast<int>(std::max<std::int64_t>(1, (deadline - now) / kNsPerMs));
        Result<std::size_t> n = device_->read(report, timeoutMs);
        if (!n) {
            lastProblem_ = n.error().message + "; reconnecting";
            device_.reset();
            ++stats_.gaps;
            backoff_.start(monotonicNs());
            return SourceEvent::Gap;
        }
        if (*n == 0) {
            continue;
        }
        const std::int64_t hostNs = options_.readClock != nullptr ? options_.readClock() : monotonicNs();
        parsed_.clear();
        Result<void> parsed = parser_.parse(std::span<const std::uint8_t>(report.data(), *n), parsed_);
        if (!parsed) {
            ++stats_.corruptFrames;
            ++stats_.dropped;
            lastProblem_ = parsed.error().message;
            continue;
        }
        stamp(parsed_, hostNs);
    }
}

std::string HidImu::describe() const {
    std::string text =
        fmt::format("IMU {:04x}:{:04x} {} at {}, layout '{}'", info_.vendorId, info_.productId,
                    info_.product.empty() ? "(unnamed)" : info_.product, info_.path, parser_.layout().name);
    if (!device_) {
        text += " [disconnected]";
    }
    if (!lastProblem_.empty()) {
        text += " (" + lastProblem_ + ")";
    }
    return text;
}

} // namespace vkface::capture
