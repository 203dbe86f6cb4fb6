// HID input reports of head-mounted IMUs: where the gyroscope and accelerometer values sit in a report, how
// they scale to rad/s and m/s², and how the sensor's axes map onto the head frame of ImuSample (x the
// subject's left, y up, z forward). A layout is chosen by the device's VID:PID from a table of known
// devices, else the generic default; every field can be overridden for a device that is not in the table.
#pragma once

#include "capture/source.hpp"

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace vkface::capture {

// out[i] = sign[i] * raw[source[i]]
struct ImuAxes {
    std::array<int, 3> source{0, 1, 2};
    std::array<float, 3> sign{1, 1, 1};
};
// "x,y,z", "-x,z,y", ...: for each head axis in turn, the sensor axis it reads and its sign.
Result<ImuAxes> parseImuAxes(const std::string& text);

struct ImuReportLayout {
    std::string name;
    std::optional<std::uint8_t> reportId; // reports whose first byte differs are ignored; none: every report
    std::size_t firstSample = 1;          // byte offset of the first sample in the report
    std::size_t sampleStride = 16;        // bytes from one sample to the next
    std::uint32_t samplesPerReport = 1;
    // Within a sample: three little-endian int16 values each, in the sensor's axes.
    std::size_t gyroOffset = 0;
    std::size_t accelOffset = 6;
    double gyroScale = 0;  // rad/s per count
    double accelScale = 0; // m/s² per count
    ImuAxes gyroAxes;
    ImuAxes accelAxes;
    // A little-endian device clock in the sample (2 or 4 bytes), or none.
    std::optional<std::size_t> ticksOffset;
    std::uint32_t ticksBytes = 4;
    double ticksPerSecond = 1e6;
    // An 8-bit sample counter, for devices that resend their latest samples in every report: samples
    // already seen are skipped.
    std::optional<std::size_t> sequenceOffset;
    double sampleRateHz = 1000; // how samples are spaced in time when the report carries no clock
};

// Generic layout: [report id] then per sample int16 gyro x,y,z (±2000 °/s full scale), int16 accel x,y,z
// (±16 g), uint32 microseconds; one sample per 17-byte report.
ImuReportLayout genericImuLayout();

struct KnownImu {
    std::uint16_t vendorId;
    std::uint16_t productId;
    ImuReportLayout layout;
};
std::span<const KnownImu> knownImus();
// The known layout for a device, else the generic one.
ImuReportLayout imuLayoutFor(std::uint16_t vendorId, std::uint16_t productId);

struct ParsedImuSample {
    std::array<float, 3> gyro{};
    std::array<float, 3> accel{};
    std::optional<std::uint64_t> ticks; // the device clock, unwrapped to 64 bits
};

// Turns reports into samples. Keeps the state that spans reports (the last sample counter, the clock's
// wrap-arounds). Not thread-safe.
class ImuReportParser {
public:
    explicit ImuReportParser(ImuReportLayout layout);
    const ImuReportLayout& layout() const { return layout_; }
    // Appends the new samples of `report` to `out`, oldest first; a report with another ID adds none. Fails
    // for a report too short for the layout.
    Result<void> parse(std::span<const std::uint8_t> report, std::vector<ParsedImuSample>& out);

private:
    ImuReportLayout layout_;
    std::optional<std::uint8_t> lastSequence_;
    std::optional<std::uint64_t> lastTicks_;
};

} // namespace vkface::capture
