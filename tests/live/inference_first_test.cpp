// The render's turn on the device comes after inference's: it waits while a step runs or a frame waits for
// one, and goes ahead after the longest wait when inference does not let up.
#include "live/inference_first.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <optional>
#include <thread>

namespace vkface::live {
namespace {

using std::chrono::milliseconds;

TEST(InferenceFirst, TheRenderWaitsForARunningStep) {
    InferenceFirst turns;
    std::optional<InferenceFirst::Step> step(std::in_place, turns);
    std::atomic<bool> returned{false}, gotTurn{false};
    std::thread render([&] {
        gotTurn = turns.awaitTurn(std::chrono::seconds(60), {});
        returned = true;
    });
    // However long this takes, the render may not go while the step runs.
    while (turns.waits() == 0) {
        std::this_thread::yield();
    }
    EXPECT_FALSE(returned.load());
    step.reset();
    render.join();
    EXPECT_TRUE(gotTurn.load());
    EXPECT_EQ(turns.waits(), 1u);
    EXPECT_EQ(turns.timeouts(), 0u);
    // Nothing running: the turn comes at once, without a wait.
    EXPECT_TRUE(turns.awaitTurn(milliseconds(0), {}));
    EXPECT_EQ(turns.waits(), 1u);
}

TEST(InferenceFirst, AWaitingFrameCountsAndTheLongestWaitEndsIt) {
    InferenceFirst turns;
    // A frame waits in a mailbox, and its thread never takes it: the render goes after the longest wait.
    EXPECT_FALSE(turns.awaitTurn(milliseconds(3), [] { return true; }));
    EXPECT_EQ(turns.waits(), 1u);
    EXPECT_EQ(turns.timeouts(), 1u);
    {
        InferenceFirst::Step step(turns);
        EXPECT_FALSE(turns.awaitTurn(milliseconds(3), [] { return false; }));
    }
    EXPECT_EQ(turns.timeouts(), 2u);
    EXPECT_TRUE(turns.awaitTurn(milliseconds(3), [] { return false; }));
    EXPECT_EQ(turns.timeouts(), 2u);
}

} // namespace
} // namespace vkface::live
