// A headset IMU over HID as an ImuSource. Reports are parsed with the layout for the device (imu_report.hpp)
// and stamped on the session clock: with a device clock in the report, sample times follow it, offset by
// the smallest host-minus-device difference seen (the reading with the least USB delay), which is let rise
// by 1 µs per report so the two clocks' drift is followed; without one, the newest sample of a report is
// stamped when it is read and earlier ones are spaced by the sample rate. A device that disappears yields
// one SourceEvent::Gap and is reopened with backoff.
#pragma once

#include "capture/backoff.hpp"
#include "capture/hid_api.hpp"
#include "capture/imu_report.hpp"
#include "capture/source.hpp"

#include <cstdint>

#include <deque>
#include <memory>
#include <optional>
#include <string>

namespace vkface::capture {

struct HidImuOptions {
    std::string device;                    // "VID:PID[:N]" in hexadecimal, or a hidraw path
    std::optional<ImuReportLayout> layout; // default: imuLayoutFor(VID, PID)
    int waitMs = 200;
    BackoffOptions reconnect;
    std::int64_t (*readClock)() = nullptr; // when a report was read; default monotonicNs (tests script it)
};

class HidImu final : public ImuSource {
public:
    // `api` must outlive the source.
    static Result<std::unique_ptr<HidImu>> open(HidApi& api, HidImuOptions options);

    Result<SourceEvent> next(ImuSample& sample) override;
    std::string describe() const override;
    SourceStats stats() const override { return stats_; }
    const ImuReportLayout& layout() const { return parser_.layout(); }
    const HidDeviceInfo& device() const { return info_; }

private:
    HidImu(HidApi& api, HidImuOptions options, HidSelector selector, HidDeviceInfo info, ImuReportLayout layout);
    Result<void> reopen();
    void stamp(std::vector<ParsedImuSample>& parsed, std::int64_t hostNs);

    HidApi& api_;
    HidImuOptions options_;
    HidSelector selector_;
    HidDeviceInfo info_;
    ImuReportParser parser_;
    std::unique_ptr<HidDevice> device_;
    Backoff backoff_;
    std::deque<ImuSample> pending_;
    std::vector<ParsedImuSample> parsed_;
    std::optional<std::int64_t> clockOffsetNs_;
    std::int64_t lastTimeNs_ = 0;
    SourceStats stats_;
    std::string lastProblem_;
};

} // namespace vkface::capture
