// When a camera's ring of past frames starts afresh: at the first frame after a gap of its source, after more
// than k frame periods without a frame, or after its clock went back; never while frames keep coming, nor
// for frames the pipeline dropped.
#include "live/camera_history.hpp"

#include <gtest/gtest.h>

namespace vkface::live {
namespace {

constexpr std::int64_t kPeriod = 33'333'333; // 30 fps

TEST(CameraHistory, SteadyFramesAndPipelineDropsKeepTheHistory) {
    CameraHistory h;
    h.configure(3, 30);
    for (int i = 0; i < 8; ++i) {
        h.arrived(i * kPeriod);
    }
    EXPECT_FALSE(h.startsAfresh(0));           // the first frame starts it anyway
    EXPECT_FALSE(h.startsAfresh(7 * kPeriod)); // the frames between were dropped by the pipeline, not the camera
    EXPECT_EQ(h.resets(), 0u);
}

TEST(CameraHistory, MoreThanKPeriodsWithoutAFrame) {
    CameraHistory h;
    h.configure(3, 30);
    h.arrived(0);
    EXPECT_FALSE(h.startsAfresh(0));
    h.arrived(3 * kPeriod); // k periods: I^(t-k) is still k frames back
    EXPECT_FALSE(h.startsAfresh(3 * kPeriod));
    h.arrived(8 * kPeriod);
    h.arrived(9 * kPeriod);
    EXPECT_TRUE(h.startsAfresh(9 * kPeriod)); // the frame after the hole was dropped: the next one resets
    h.arrived(10 * kPeriod);
    EXPECT_FALSE(h.startsAfresh(10 * kPeriod));
    EXPECT_EQ(h.resets(), 1u);
}

TEST(CameraHistory, ABreakAfterTheFrameRunIsForTheNextFrame) {
    CameraHistory h;
    h.configure(5, 60);
    h.arrived(1'000'000'000);
    EXPECT_FALSE(h.startsAfresh(1'000'000'000));
    h.arrived(1'016'000'000);
    h.lost(); // unplugged, and back at once: the gap counts, not the time
    h.arrived(1'032'000'000);
    EXPECT_FALSE(h.startsAfresh(1'016'000'000)); // a frame from before the gap, taken late
    EXPECT_TRUE(h.startsAfresh(1'032'000'000));
    h.arrived(500'000'000); // a camera that restarted its clock
    EXPECT_TRUE(h.startsAfresh(500'000'000));
    EXPECT_EQ(h.resets(), 2u);
    h.lost();
    h.arrived(600'000'000);
    h.restart(); // a new model: its next frame starts the history without counting as a reset
    EXPECT_FALSE(h.startsAfresh(600'000'000));
    EXPECT_EQ(h.resets(), 2u);
}

} // namespace
} // namespace vkface::live
