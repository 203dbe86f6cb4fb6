// `vkface run --window`: the avatar in a window on a virtual display (ctest runs this binary under xvfb-run),
// a frame presented per mouth frame, with validation on.
#include "live/pipeline.hpp"
#include "tests/live/session_fixture.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>

namespace vkface::live {
namespace {

TEST(LiveWindow, PresentsEveryProcessedFrame) {
    const std::size_t messagesAtStart = vkface::testing::validationLog().size();
    vkface::testing::TempDir dir;
    vkface::testing::recordLiveSession(dir / "session");
    auto sources = openReplaySources(dir / "session", /*fast=*/true);
    ASSERT_TRUE(sources) << sources.error().message;
    PipelineOptions o = vkface::testing::livePipelineOptions();
    o.window = true;
    o.windowWidth = 160;
    o.windowHeight = 120;
    Controls controls;
    std::atomic<bool> stop{false};
    auto summary = runPipeline(*sources, {}, o, controls, stop);
    ASSERT_TRUE(summary) << summary.error().message;
    EXPECT_EQ(summary->mouth.processed, std::uint64_t(vkface::testing::kMouthFrames));
    EXPECT_EQ(summary->windowFrames, summary->mouth.processed);
    EXPECT_EQ(vkface::testing::validationLog().size(), messagesAtStart)
        << vkface::testing::validationLog().since(messagesAtStart);
}

} // namespace
} // namespace vkface::live
