#include "live/latest_frame.hpp"

#include <gtest/gtest.h>

#include <thread>

namespace vkface::live {
namespace {

using namespace std::chrono_literals;

capture::Frame frameAt(std::int64_t timeNs, std::uint64_t sequence) {
    capture::Frame f;
    f.reshape(4, 2, capture::PixelFormat::Gray8);
    f.timeNs = timeNs;
    f.sequence = sequence;
    return f;
}

constexpr std::int64_t kPeriod = 33'333'333;

// The newest frame wins: a frame replaced before inference took it is dropped and counted, never queued.
TEST(LatestFrame, NewestWinsAndSupersededAreCounted) {
    ManualClock clock;
    LatestFrame slot(clock, kPeriod);
    for (std::uint64_t i = 0; i < 3; ++i) {
        capture::Frame f = frameAt(std::int64_t(i), i);
        slot.put(f);
    }
    ArrivedFrame out;
    ASSERT_EQ(slot.take(out, 0ms), TakeResult::Frame);
    EXPECT_EQ(out.frame.sequence, 2u);
    EXPECT_EQ(slot.take(out, 0ms), TakeResult::Timeout); // nothing was queued behind it
    const MailboxCounts c = slot.counts();
    EXPECT_EQ(c.arrived, 3u);
    EXPECT_EQ(c.taken, 1u);
    EXPECT_EQ(c.superseded, 2u);
    EXPECT_EQ(c.late, 0u);
}

// A frame older than one period when inference comes to it is late: dropped and counted; a younger one runs.
TEST(LatestFrame, LateFramesAreDroppedByTheInjectedClock) {
    ManualClock clock(1'000'000'000);
    LatestFrame slot(clock, kPeriod);
    capture::Frame f = frameAt(0, 7);
    slot.put(f);
    clock.advance(kPeriod + 1);
    ArrivedFrame out;
    EXPECT_EQ(slot.take(out, 0ms), TakeResult::Timeout);
    EXPECT_EQ(slot.counts().late, 1u);

    f = frameAt(1, 8);
    slot.put(f);
    clock.advance(kPeriod); // exactly one period old: still on time
    ASSERT_EQ(slot.take(out, 0ms), TakeResult::Frame);
    EXPECT_EQ(out.frame.sequence, 8u);
    EXPECT_EQ(out.arrivalNs, 1'000'000'000 + kPeriod + 1);
    EXPECT_EQ(slot.counts().late, 1u);
    EXPECT_EQ(slot.counts().taken, 1u);
}

// Buffers are swapped, not copied: the producer gets the consumer's old buffer back to fill.
TEST(LatestFrame, BuffersAreReused) {
    ManualClock clock;
    LatestFrame slot(clock, 0);
    capture::Frame a = frameAt(0, 1);
    const std::uint8_t* storage = a.pixels.data();
    slot.put(a);
    ArrivedFrame out;
    ASSERT_TRUE(slot.takeIfNew(out));
    EXPECT_EQ(out.frame.pixels.data(), storage);
    EXPECT_FALSE(slot.takeIfNew(out));
}

TEST(LatestFrame, CloseWakesTheConsumerOnceEmpty) {
    ManualClock clock;
    LatestFrame slot(clock, 0);
    capture::Frame f = frameAt(0, 1);
    slot.put(f);
    slot.close();
    ArrivedFrame out;
    EXPECT_EQ(slot.take(out, 0ms), TakeResult::Frame); // what came before the close is still delivered
    std::thread closer([&] { slot.close(); });
    EXPECT_EQ(slot.take(out, 10s), TakeResult::Closed);
    closer.join();
}

} // namespace
} // namespace vkface::live
