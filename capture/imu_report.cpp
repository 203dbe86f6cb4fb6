#include "capture/imu_report.hpp"

#include <algorithm>
#include <fmt/format.h>
#include <numbers>
#include <sstream>

namespace vkface::capture {

namespace {

constexpr double kGravity = 9.80665;
constexpr double kDegree = std::numbers::pi / 180.0;

std::int16_t int16At(std::span<const std::uint8_t> bytes, std::size_t offset) {
    return static_cast<std::int16_t>(static_cast<std::uint16_t>(bytes[offset] | (bytes[offset + 1] << 8)));
}

std::uint32_t uintAt(std::span<const std::uint8_t> bytes, std::size_t offset, std::uint32_t size) {
    std::uint32_t value = 0;
    for (std::uint32_t i = 0; i < size; ++i) {
        value |= static_cast<std::uint32_t>(bytes[offset + i]) << (8 * i);
    }
    return value;
}

std::array<float, 3> vectorAt(std::span<const std::uint8_t> bytes, std::size_t offset, double scale,
                              const ImuAxes& axes) {
    const std::array<double, 3> raw{static_cast<double>(int16At(bytes, offset)),
                                    static_cast<double>(int16At(bytes, offset + 2)),
                                    static_cast<double>(int16At(bytes, offset + 4))};
    std::array<float, 3> out{};
    for (int i = 0; i < 3; ++i) {
        out[i] = static_cast<float>(axes.sign[i] * raw[axes.source[i]] * scale);
    }
    return out;
}

std::vector<KnownImu> makeKnownImus() {
    std::vector<KnownImu> known;
    // HTC Vive headset IMU (the Lighthouse FPGA receiver, 28de:2000): report 32 carries the 3 latest samples
    // (int16 accel, int16 gyro, uint32 48 MHz ticks, uint8 counter), resent until newer ones replace them.
    // Ranges are the factory defaults (±4 g, ±8.7 rad/s), as OpenHMD reads them; its sensor axes
    // (x, -y, -z in OpenHMD's x right, y up, z back) become (-x, -y, z) in the head frame here.
    ImuReportLayout vive;
    vive.name = "htc-vive";
    vive.reportId = 32;
    vive.firstSample = 1;
    vive.sampleStride = 17;
    vive.samplesPerReport = 3;
    vive.accelOffset = 0;
    vive.gyroOffset = 6;
    vive.accelScale = 4.0 * 9.81 / 32768.0;
    vive.gyroScale = 8.7 / 32768.0;
    vive.accelAxes = {{0, 1, 2}, {-1, -1, 1}};
    vive.gyroAxes = {{0, 1, 2}, {-1, -1, 1}};
    vive.ticksOffset = 12;
    vive.ticksBytes = 4;
    vive.ticksPerSecond = 48e6;
    vive.sequenceOffset = 16;
    known.push_back({0x28de, 0x2000, vive});
    return known;
}

} // namespace

Result<ImuAxes> parseImuAxes(const std::string& text) {
    ImuAxes axes;
    std::stringstream stream(text);
    std::string item;
    int i = 0;
    std::array<bool, 3> used{};
    while (std::getline(stream, item, ',')) {
        float sign = 1;
        if (!item.empty() && (item[0] == '-' || item[0] == '+')) {
            sign = item[0] == '-' ? -1.0f : 1.0f;
            item.erase(0, 1);
        }
        const int source = item == "x" ? 0 : item == "y" ? 1 : item == "z" ? 2 : -1;
        if (i >= 3 || source < 0 || used[source]) {
            i = -1;
            break;
        }
        used[source] = true;
        axes.source[i] = source;
        axes.sign[i] = sign;
        ++i;
    }
    if (i != 3) {
        return makeError(fmt::format("axis mapping '{}' is not three distinct sensor axes with optional signs, "
                                     "e.g. 'x,y,z' or '-x,z,y'",
                                     text));
    }
    return axes;
}

ImuReportLayout genericImuLayout() {
    ImuReportLayout layout;
    layout.name = "generic";
    layout.firstSample = 1;
    layout.sampleStride = 16;
    layout.samplesPerReport = 1;
    layout.gyroOffset = 0;
    layout.accelOffset = 6;
    layout.gyroScale = 2000.0 / 32768.0 * kDegree;
    layout.accelScale = 16.0 * kGravity / 32768.0;
    layout.ticksOffset = 12;
    layout.ticksBytes = 4;
    layout.ticksPerSecond = 1e6;
    return layout;
}

std::span<const KnownImu> knownImus() {
    static const std::vector<KnownImu> known = makeKnownImus();
    return known;
}

ImuReportLayout imuLayoutFor(std::uint16_t vendorId, std::uint16_t productId) {
    for (const KnownImu& k : knownImus()) {
        if (k.vendorId == vendorId && k.productId == productId) {
            return k.layout;
        }
    }
    return genericImuLayout();
}

ImuReportParser::ImuReportParser(ImuReportLayout layout)
    : layout_(std::move(layout)) {
    VKFACE_CHECK(layout_.samplesPerReport >= 1 && (layout_.ticksBytes == 2 || layout_.ticksBytes == 4));
}

Result<void> ImuReportParser::parse(std::span<const std::uint8_t> report, std::vector<ParsedImuSample>& out) {
    if (report.empty() || (layout_.reportId && report[0] != *layout_.reportId)) {
        return {};
    }
    std::size_t sampleBytes = std::max(layout_.gyroOffset, layout_.accelOffset) + 6;
    if (layout_.ticksOffset) {
        sampleBytes = std::max(sampleBytes, *layout_.ticksOffset + layout_.ticksBytes);
    }
    if (layout_.sequenceOffset) {
        sampleBytes = std::max(sampleBytes, *layout_.sequenceOffset + 1);
    }
    const std::size_t needed =
        layout_.firstSample + (layout_.samplesPerReport - 1) * layout_.sampleStride + sampleBytes;
    if (report.size() < needed) {
        return makeError(fmt::format("IMU report of {} bytes is shorter than the {} bytes of the '{}' layout",
                                     report.size(), needed, layout_.name));
    }

    struct Slot {
        std::size_t offset;
        int age; // how far past the last sample seen, by the device's counter
    };
    std::vector<Slot> slots;
    auto sequenceAt = [&](std::uint32_t i) {
        return report[layout_.firstSample + i * layout_.sampleStride + *layout_.sequenceOffset];
    };
    if (layout_.sequenceOffset && !lastSequence_) {
        // The first report: the stream starts at its oldest sample, the one every other follows.
        for (std::uint32_t i = 0; i < layout_.samplesPerReport; ++i) {
            bool oldest = true;
            for (std::uint32_t j = 0; j < layout_.samplesPerReport; ++j) {
                oldest = oldest && static_cast<std::uint8_t>(sequenceAt(j) - sequenceAt(i)) < 128;
            }
            if (oldest) {
                lastSequence_ = static_cast<std::uint8_t>(sequenceAt(i) - 1);
                break;
            }
        }
        if (!lastSequence_) {
            lastSequence_ = static_cast<std::uint8_t>(sequenceAt(0) - 1);
        }
    }
    for (std::uint32_t i = 0; i < layout_.samplesPerReport; ++i) {
        const std::size_t offset = layout_.firstSample + i * layout_.sampleStride;
        int age = static_cast<int>(i) + 1;
        if (layout_.sequenceOffset) {
            age = static_cast<std::uint8_t>(sequenceAt(i) - *lastSequence_);
            if (age == 0 || age >= 128) {
                continue; // seen already, or older
            }
        }
        slots.push_back({offset, age});
    }
    std::stable_sort(slots.begin(), slots.end(), [](const Slot& a, const Slot& b) { return a.age < b.age; });

    for (const Slot& s : slots) {
        std::span<const std::uint8_t> sample = report.subspan(s.offset);
        ParsedImuSample parsed;
        parsed.gyro = vectorAt(sample, layout_.gyroOffset, layout_.gyroScale, layout_.gyroAxes);
        parsed.accel = vectorAt(sample, layout_.accelOffset, layout_.accelScale, layout_.accelAxes);
        if (layout_.ticksOffset) {
            const std::uint32_t raw = uintAt(sample, *layout_.ticksOffset, layout_.ticksBytes);
            const std::uint64_t mask = layout_.ticksBytes == 4 ? 0xffffffffull : 0xffffull;
            std::uint64_t ticks = raw;
            if (lastTicks_) {
                ticks = *lastTicks_ + ((raw - (*lastTicks_ & mask)) & mask);
            }
            lastTicks_ = ticks;
            parsed.ticks = ticks;
        }
        if (layout_.sequenceOffset) {
            lastSequence_ = sample[*layout_.sequenceOffset];
        }
        out.push_back(parsed);
    }
    return {};
}

} // namespace vkface::capture
