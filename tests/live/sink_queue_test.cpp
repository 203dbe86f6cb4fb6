#include "live/sink_queue.hpp"

#include <gtest/gtest.h>

#include <condition_variable>
#include <mutex>

namespace vkface::live {
namespace {

// A sink that blocks until released: what a stalled disk or network looks like to the pipeline.
struct Gate {
    std::mutex mutex;
    std::condition_variable cv;
    bool open = false;
    int entered = 0;
    void wait() {
        std::unique_lock lock(mutex);
        ++entered;
        cv.notify_all();
        cv.wait(lock, [this] { return open; });
    }
    void waitEntered(int n) {
        std::unique_lock lock(mutex);
        cv.wait(lock, [&] { return entered >= n; });
    }
    void release() {
        std::lock_guard lock(mutex);
        open = true;
        cv.notify_all();
    }
};

// The producer never waits: with the sink stalled, items past the queue's capacity are dropped and counted,
// and what was queued is written once the sink moves again.
TEST(SinkQueue, ASlowSinkDropsInsteadOfBlocking) {
    Gate gate;
    std::vector<int> written;
    SinkQueue<int> q("slow", 2, [&](int& v) -> Result<void> {
        gate.wait();
        written.push_back(v);
        return {};
    });
    EXPECT_TRUE(q.offer(0));
    gate.waitEntered(1); // item 0 is in the sink, stuck
    EXPECT_TRUE(q.offer(1));
    EXPECT_TRUE(q.offer(2));
    for (int i = 3; i < 10; ++i) {
        EXPECT_FALSE(q.offer(i)); // the queue holds 1 and 2; everything else is dropped at once
    }
    gate.release();
    ASSERT_TRUE(q.finish());
    EXPECT_EQ(written, (std::vector<int>{0, 1, 2}));
    const SinkCounts c = q.counts();
    EXPECT_EQ(c.offered, 10u);
    EXPECT_EQ(c.written, 3u);
    EXPECT_EQ(c.dropped, 7u);
}

// A sink's first error stops it; its later items are dropped and the error comes back from finish(), named.
TEST(SinkQueue, AFailedSinkStopsAndReports) {
    int calls = 0;
    bool finished = false;
    SinkQueue<int> q(
        "the CSV", 8,
        [&](int& v) -> Result<void> {
            ++calls;
            if (v == 1) {
                return makeError("disk full");
            }
            return {};
        },
        [&] {
            finished = true;
            return Result<void>();
        });
    for (int i = 0; i < 4; ++i) {
        q.offer(i);
    }
    Result<void> r = q.finish();
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().message, "the CSV: disk full");
    EXPECT_EQ(calls, 2);
    EXPECT_TRUE(finished);
    EXPECT_EQ(q.counts().written, 1u);
    EXPECT_EQ(q.counts().dropped, 3u);
    EXPECT_FALSE(q.offer(9)); // finished: dropped
}

} // namespace
} // namespace vkface::live
