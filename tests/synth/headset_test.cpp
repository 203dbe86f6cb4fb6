#include "synth/headset.hpp"

#include "tests/synth/synth_fixture.hpp"

#include <gtest/gtest.h>

namespace vkface::synth {
namespace {

using testing::testConditions;
using testing::testIdentity;
using testing::testMoment;

class HeadsetTest : public vkface::testing::DeviceTest {
protected:
    std::unique_ptr<SyntheticHeadset> make(const SessionConditions& conditions) {
        HeadsetOptions o;
        o.mouth = {80, 60, 1.2f};
        o.eye = {40, 30, 1.2f};
        Result<std::unique_ptr<SyntheticHeadset>> h =
            SyntheticHeadset::create(device(), testIdentity(5), conditions, o);
        EXPECT_TRUE(h) << h.error().message;
        return h ? std::move(h).value() : nullptr;
    }
};

double meanOf(const renderer::Image& image) {
    double sum = 0;
    for (std::uint8_t v : image.pixels) {
        sum += v;
    }
    return sum / static_cast<double>(image.pixels.size());
}

TEST_F(HeadsetTest, FramesAreDeterministicAndTheNoiseFollowsTheFrameIndex) {
    auto headset = make(testConditions());
    ASSERT_TRUE(headset);
    const Moment m = testMoment(0.1);
    auto a = headset->frame(Camera::Mouth, m, 7);
    auto b = headset->frame(Camera::Mouth, m, 7);
    auto c = headset->frame(Camera::Mouth, m, 8);
    ASSERT_TRUE(a && b && c);
    EXPECT_EQ(a->channels, 3u);
    EXPECT_EQ(a->width, 80u);
    EXPECT_EQ(a->pixels, b->pixels);
    EXPECT_NE(a->pixels, c->pixels);
    EXPECT_LT(renderer::compareImages(*a, *c, 8).fractionOver, 0.01) << "only the noise differs";

    auto eye = headset->frame(Camera::Eye, m, 7);
    ASSERT_TRUE(eye);
    EXPECT_EQ(eye->channels, 1u);
    EXPECT_EQ(eye->width, 40u);
}

TEST_F(HeadsetTest, LightingSlippageAndExpressionChangeTheImage) {
    SessionConditions bright = testConditions();
    bright.lighting = {1.0f, 1.0f};
    bright.noise = 0;
    SessionConditions dark = bright;
    dark.lighting = {0.0f, 0.3f};
    auto lit = make(bright);
    auto unlit = make(dark);
    ASSERT_TRUE(lit && unlit);
    const Moment m = testMoment(0.0);
    auto l = lit->frame(Camera::Mouth, m, 0);
    auto d = unlit->frame(Camera::Mouth, m, 0);
    ASSERT_TRUE(l && d);
    EXPECT_GT(meanOf(*l), meanOf(*d) + 10);

    Moment drifted = m;
    drifted.progress = 1.0;
    auto s = lit->frame(Camera::Mouth, drifted, 0);
    ASSERT_TRUE(s);
    EXPECT_GT(renderer::compareImages(*l, *s, 16).fractionOver, 0.01) << "the headset slipped over the session";

    auto open = lit->frame(Camera::Mouth, testMoment(0.3), 0);
    ASSERT_TRUE(open);
    EXPECT_GT(renderer::compareImages(*l, *open, 16).fractionOver, 0.02) << "the jaw opened";
}

TEST(Slippage, DriftsSmoothlyFromTheStartToTheEnd) {
    const SessionConditions c = testConditions();
    EXPECT_EQ(slippageAt(c, 0).rotation, c.slippage.rotation);
    const renderer::Slippage end = slippageAt(c, 1);
    EXPECT_NEAR(end.translation.x, c.slippage.translation.x + c.slippageDrift.translation.x, 1e-7);
    const renderer::Slippage mid = slippageAt(c, 0.5);
    EXPECT_NEAR(mid.rotation.y, c.slippage.rotation.y + 0.5f * c.slippageDrift.rotation.y, 1e-7);
    EXPECT_EQ(slippageAt(c, 2).rotation, end.rotation);
}

} // namespace
} // namespace vkface::synth
