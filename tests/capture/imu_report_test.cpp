#include "capture/clock.hpp"
#include "capture/hid_imu.hpp"
#include "capture/imu_report.hpp"

#include <cmath>
#include <gtest/gtest.h>
#include <numbers>

namespace vkface::capture {
namespace {

void putInt16(std::vector<std::uint8_t>& out, int value) {
    const auto v = static_cast<std::uint16_t>(static_cast<std::int16_t>(value));
    out.push_back(static_cast<std::uint8_t>(v & 0xff));
    out.push_back(static_cast<std::uint8_t>(v >> 8));
}

void putUint32(std::vector<std::uint8_t>& out, std::uint32_t v) {
    for (int i = 0; i < 4; ++i) {
        out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
    }
}

// The generic layout: [id] gyro xyz, accel xyz (int16), microseconds (uint32).
std::vector<std::uint8_t> genericReport(std::array<int, 3> gyro, std::array<int, 3> accel, std::uint32_t us) {
    std::vector<std::uint8_t> r{1};
    for (int g : gyro) {
        putInt16(r, g);
    }
    for (int a : accel) {
        putInt16(r, a);
    }
    putUint32(r, us);
    return r;
}

struct ViveSample {
    std::array<int, 3> accel;
    std::array<int, 3> gyro;
    std::uint32_t ticks;
    std::uint8_t seq;
};

std::vector<std::uint8_t> viveReport(const std::array<ViveSample, 3>& samples) {
    std::vector<std::uint8_t> r{32};
    for (const ViveSample& s : samples) {
        for (int a : s.accel) {
            putInt16(r, a);
        }
        for (int g : s.gyro) {
            putInt16(r, g);
        }
        putUint32(r, s.ticks);
        r.push_back(s.seq);
    }
    return r;
}

TEST(ImuReport, GenericLayoutScalesAndMapsAxes) {
    ImuReportLayout layout = genericImuLayout();
    layout.gyroAxes = parseImuAxes("-y,x,z").value();
    ImuReportParser parser(layout);
    std::vector<ParsedImuSample> out;
    ASSERT_TRUE(parser.parse(genericReport({1000, -2000, 300}, {0, 2048, -1024}, 12345), out).ok());
    ASSERT_EQ(out.size(), 1u);
    const double degree = std::numbers::pi / 180;
    EXPECT_NEAR(out[0].gyro[0], 2000 * 2000.0 / 32768 * degree, 1e-5); // -y
    EXPECT_NEAR(out[0].gyro[1], 1000 * 2000.0 / 32768 * degree, 1e-5); // x
    EXPECT_NEAR(out[0].gyro[2], 300 * 2000.0 / 32768 * degree, 1e-5);
    EXPECT_NEAR(out[0].accel[1], 2048 * 16 * 9.80665 / 32768, 1e-4); // 1 g
    EXPECT_NEAR(out[0].accel[2], -0.5 * 9.80665, 1e-4);
    EXPECT_EQ(out[0].ticks, 12345u);
}

TEST(ImuReport, SkipsReportsOfOtherIdsAndRefusesShortOnes) {
    ImuReportLayout layout = genericImuLayout();
    layout.reportId = 1;
    ImuReportParser parser(layout);
    std::vector<ParsedImuSample> out;
    std::vector<std::uint8_t> other = genericReport({1, 2, 3}, {4, 5, 6}, 7);
    other[0] = 9;
    ASSERT_TRUE(parser.parse(other, out).ok());
    EXPECT_TRUE(out.empty());
    std::vector<std::uint8_t> truncated = genericReport({1, 2, 3}, {4, 5, 6}, 7);
    truncated.resize(10);
    Result<void> r = parser.parse(truncated, out);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("shorter"), std::string::npos) << r.error().message;
}

TEST(ImuReport, ViveReportsYieldOnlyNewSamplesAcrossCounterAndClockWraps) {
    ImuReportParser parser(imuLayoutFor(0x28de, 0x2000));
    EXPECT_EQ(parser.layout().name, "htc-vive");
    std::vector<ParsedImuSample> out;
    const std::uint32_t t0 = 0xffffffffu - 48000; // the 48 MHz clock wraps after the second sample
    // Samples arrive in a ring: the report's slots are not in time order.
    ASSERT_TRUE(parser
                    .parse(viveReport({{{{0, 8192, 0}, {100, 0, 0}, t0 + 96000, 254},
                                        {{0, 8192, 0}, {100, 0, 0}, t0, 252},
                                        {{0, 8192, 0}, {100, 0, 0}, t0 + 48000, 253}}}),
                           out)
                    .ok());
    ASSERT_EQ(out.size(), 3u);
    EXPECT_EQ(*out[1].ticks - *out[0].ticks, 48000u);
    EXPECT_EQ(*out[2].ticks - *out[1].ticks, 48000u); // across the wrap
    // 8192 counts of ±4 g on the sensor's y is -1 g on the head's y (the layout's axis signs).
    EXPECT_NEAR(out[0].accel[1], -9.81, 1e-3);
    EXPECT_NEAR(out[0].gyro[0], -100 * 8.7 / 32768, 1e-6);

    out.clear();
    ASSERT_TRUE(parser
                    .parse(viveReport({{{{0, 8192, 0}, {0, 0, 0}, t0 + 96000, 254},
                                        {{0, 8192, 0}, {0, 0, 0}, t0 + 144000, 255},
                                        {{0, 8192, 0}, {0, 0, 0}, t0 + 192000, 0}}}),
                           out)
                    .ok());
    ASSERT_EQ(out.size(), 2u); // 254 was seen; 255 and 0 are new, across the counter's wrap
    EXPECT_EQ(*out[1].ticks - *out[0].ticks, 48000u);
}

TEST(ImuReport, ParsesAxisMappings) {
    Result<ImuAxes> axes = parseImuAxes("z,-x,y");
    ASSERT_TRUE(axes.ok());
    EXPECT_EQ(axes->source, (std::array<int, 3>{2, 0, 1}));
    EXPECT_EQ(axes->sign, (std::array<float, 3>{1, -1, 1}));
    for (const char* bad : {"x,y", "x,x,z", "x,y,w", "x,y,z,x", ""}) {
        EXPECT_FALSE(parseImuAxes(bad).ok()) << bad;
    }
}

TEST(HidSelector, ParsesVidPidAndPaths) {
    Result<HidSelector> s = parseHidSelector("28de:2000:1");
    ASSERT_TRUE(s.ok());
    EXPECT_EQ(*s->vendorId, 0x28de);
    EXPECT_EQ(*s->productId, 0x2000);
    EXPECT_EQ(s->index, 1);
    EXPECT_EQ(parseHidSelector("/dev/hidraw3")->path, "/dev/hidraw3");
    for (const char* bad : {"28de", "28de:zz", "12345:1", "a:b:c:d"}) {
        Result<HidSelector> r = parseHidSelector(bad);
        ASSERT_FALSE(r.ok()) << bad;
        EXPECT_NE(r.error().message.find("VID:PID"), std::string::npos);
    }
}

HidImuOptions imuOptions(const std::string& device) {
    HidImuOptions o;
    o.device = device;
    o.waitMs = 20;
    o.reconnect = {1'000'000, 4'000'000};
    return o;
}

// When each report is read, as the test scripts it: report r at 3 ms × (r + 1) after its first sample, plus
// a USB and scheduling delay.
std::vector<std::int64_t> gReadTimes;
std::size_t gReads = 0;
std::int64_t scriptedReadClock() {
    return gReadTimes.at(gReads++);
}

TEST(HidImu, ReadsAScriptedHeadsetAndStampsSamplesByItsClock) {
    ScriptedHid hid;
    hid.add({"/dev/hidraw1", 0x28de, 0x2000, "Valve", "Lighthouse FPGA RX", "", 0});
    HidImuOptions options = imuOptions("28de:2000");
    options.readClock = scriptedReadClock;
    Result<std::unique_ptr<HidImu>> opened = HidImu::open(hid, options);
    ASSERT_TRUE(opened.ok()) << opened.error().message;
    HidImu& imu = **opened;
    EXPECT_EQ(imu.layout().name, "htc-vive");
    const std::int64_t base = 5'000'000'000;
    const std::int64_t delays[] = {900'000, 200'000, 400'000, 200'000}; // the first read is the slowest
    gReads = 0;
    gReadTimes.clear();
    for (std::uint32_t r = 0; r < 4; ++r) {
        std::array<ViveSample, 3> s{};
        for (std::uint32_t i = 0; i < 3; ++i) {
            const std::uint32_t n = r * 3 + i;
            s[i] = {{0, -8192, 0}, {static_cast<int>(n), 0, 0}, n * 48000, static_cast<std::uint8_t>(n)};
        }
        hid.queueReport("/dev/hidraw1", viveReport(s));
        gReadTimes.push_back(base + (r * 3 + 2) * kNsPerMs + delays[r]);
    }
    ImuSample sample;
    std::vector<ImuSample> got;
    while (got.size() < 12) {
        Result<SourceEvent> e = imu.next(sample);
        ASSERT_TRUE(e.ok());
        ASSERT_NE(*e, SourceEvent::Idle) << "samples went missing";
        if (*e == SourceEvent::Frame) {
            got.push_back(sample);
        }
    }
    for (std::size_t i = 1; i < got.size(); ++i) {
        EXPECT_NEAR(got[i].gyro[0] - got[i - 1].gyro[0], -8.7 / 32768, 1e-7); // in order, none repeated
        EXPECT_GT(got[i].timeNs, got[i - 1].timeNs);
    }
    // Sample n was taken at n ms on the device clock. The host-minus-device offset is the smallest seen (the
    // 200 µs delay of the second report, then relaxed by 1 µs a report), so from the second report on
    // samples sit at their device time plus that offset: 200 µs after the truth, 1 ms apart.
    for (std::size_t n = 3; n < 6; ++n) {
        EXPECT_EQ(got[n].timeNs, base + static_cast<std::int64_t>(n) * kNsPerMs + 200'000);
    }
    for (std::size_t n = 6; n < 12; ++n) {
        EXPECT_NEAR(static_cast<double>(got[n].timeNs - base - static_cast<std::int64_t>(n) * kNsPerMs), 200'000,
                    2'000);
    }
    // The first report, read late, is placed by its own delay: never after the moment it was read.
    EXPECT_EQ(got[2].timeNs, gReadTimes[0]);
    EXPECT_NEAR(got[0].accel[1], 9.81, 1e-3);
    EXPECT_EQ(imu.stats().delivered, 12u);
}

TEST(HidImu, SeesAGapWhenUnpluggedAndResumesWhenBack) {
    ScriptedHid hid;
    hid.add({"/dev/hidraw4", 0x1234, 0x5678, "Acme", "Head Tracker", "", 0});
    Result<std::unique_ptr<HidImu>> opened = HidImu::open(hid, imuOptions("1234:5678"));
    ASSERT_TRUE(opened.ok()) << opened.error().message;
    HidImu& imu = **opened;
    EXPECT_EQ(imu.layout().name, "generic");
    hid.queueReport("/dev/hidraw4", genericReport({0, 0, 0}, {0, 2048, 0}, 1000));
    ImuSample sample;
    ASSERT_EQ(imu.next(sample).value(), SourceEvent::Frame);
    hid.unplug("/dev/hidraw4");
    ASSERT_EQ(imu.next(sample).value(), SourceEvent::Gap);
    EXPECT_EQ(imu.next(sample).value(), SourceEvent::Idle);
    EXPECT_NE(imu.describe().find("disconnected"), std::string::npos);
    hid.replug("/dev/hidraw4");
    Result<SourceEvent> e = imu.next(sample); // reopens, then waits for a report
    ASSERT_TRUE(e.ok());
    hid.queueReport("/dev/hidraw4", genericReport({0, 0, 0}, {0, 2048, 0}, 5000));
    for (int i = 0; i < 10 && *e != SourceEvent::Frame; ++i) {
        e = imu.next(sample);
    }
    ASSERT_EQ(*e, SourceEvent::Frame);
    EXPECT_NEAR(sample.accel[1], 9.80665, 1e-3);
    EXPECT_EQ(imu.stats().gaps, 1u);
    EXPECT_EQ(imu.stats().reconnects, 1u);
}

TEST(HidImu, SaysWhenNoSuchDeviceIsConnected) {
    ScriptedHid hid;
    Result<std::unique_ptr<HidImu>> opened = HidImu::open(hid, imuOptions("28de:2000"));
    ASSERT_FALSE(opened.ok());
    EXPECT_NE(opened.error().message.find("no HID device 28de:2000"), std::string::npos) << opened.error().message;
}

} // namespace
} // namespace vkface::capture
