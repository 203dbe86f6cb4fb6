// Rendered images of the reference head: golden images, and what the cameras, lighting and head pose do.
//
// Golden images live in tests/renderer/golden/ (160 × 120). A render matches its golden image when the mean
// absolute difference over all samples is at most 1.5 levels (of 255) and at most 1% of samples differ by
// more than 24 levels: room for another driver's rounding and rasterisation rules, not for a changed face.
// To regenerate them after an intended change, run the tests with VKFACE_UPDATE_GOLDEN=1 and review the
// new pictures before committing them.
#include "renderer/window.hpp"
#include "rig/rig.hpp"
#include "tests/renderer/renderer_fixture.hpp"

#include <gtest/gtest.h>

#include <cstdlib>

namespace vkface::renderer {
namespace {

using testing::referenceAvatar;
using testing::renderShapes;
using testing::ShapeWeights;

constexpr std::uint32_t kWidth = 160, kHeight = 120;
// EveryLowerFaceShapeShowsInTheMouthCamera: the share of samples a shape at 0.7 must change by more than 8 levels
// (the faintest, cheek squint, changes 2.3%; before the reference head was fixed it changed none).
constexpr double kVisibleShare = 0.015;

class HeadsetViews : public vkface::testing::DeviceTest {};

double meanLevel(const Image& image) {
    double sum = 0;
    for (std::uint8_t p : image.pixels) {
        sum += p;
    }
    return sum / double(image.pixels.size());
}

struct Golden {
    const char* name;
    ViewKind view;
    ShapeWeights shapes;
};

class GoldenImage : public vkface::testing::DeviceTest, public ::testing::WithParamInterface<Golden> {};

TEST_P(GoldenImage, MatchesTheCommittedImage) {
    const Golden& g = GetParam();
    ViewSpec view;
    view.kind = g.view;
    auto image = renderShapes(device(), referenceAvatar(), g.shapes, view, kWidth, kHeight);
    ASSERT_TRUE(image) << image.error().message;
    const std::filesystem::path path = std::filesystem::path("tests/renderer/golden") / (std::string(g.name) + ".png");
    const char* update = std::getenv("VKFACE_UPDATE_GOLDEN");
    if (update && std::string(update) == "1") {
        ASSERT_TRUE(writePng(path, *image));
        GTEST_SKIP() << "wrote " << path << "; review it, then run again without VKFACE_UPDATE_GOLDEN";
    }
    auto golden = readPng(path, image->channels);
    ASSERT_TRUE(golden) << golden.error().message << " (VKFACE_UPDATE_GOLDEN=1 writes it)";
    ASSERT_EQ(golden->width, image->width);
    ASSERT_EQ(golden->height, image->height);
    const ImageDifference d = compareImages(*image, *golden, 24);
    if (d.meanAbs > 1.5 || d.fractionOver > 0.01) {
        const std::filesystem::path got = std::filesystem::temp_directory_path() / (std::string(g.name) + ".got.png");
        (void)writePng(got, *image);
        FAIL() << g.name << ": mean difference " << d.meanAbs << ", " << 100.0 * d.fractionOver
               << "% of samples off by more than 24 (max " << d.maxAbs << "); this render is in " << got;
    }
}

INSTANTIATE_TEST_SUITE_P(ReferenceHead, GoldenImage,
                         ::testing::Values(Golden{"neutral_front", ViewKind::Front, {}},
                                           Golden{"jaw_open_mouth", ViewKind::Mouth, {{"jawOpen", 1.0f}}},
                                           Golden{"tongue_out_mouth", ViewKind::Mouth, {{"tongueOut", 1.0f}}},
                                           Golden{"blink_eye", ViewKind::Eye, {{"eyeBlinkLeft", 1.0f}}}),
                         [](const ::testing::TestParamInfo<Golden>& param) {
                             std::string name = param.param.name;
                             std::erase(name, '_');
                             return name;
                         });

TEST_F(HeadsetViews, TheMouthCameraSeesEachMouthShapeDifferently) {
    // The synthetic user's images must tell shapes apart, or the networks have nothing to learn from.
    ViewSpec view;
    view.kind = ViewKind::Mouth;
    const std::vector<std::pair<const char*, ShapeWeights>> shapes = {
        {"neutral", {}},
        {"jawOpen", {{"jawOpen", 1.0f}}},
        {"mouthPucker", {{"mouthPucker", 1.0f}}},
        {"smile", {{"mouthSmileLeft", 1.0f}, {"mouthSmileRight", 1.0f}}},
        {"tongueOut", {{"tongueOut", 1.0f}}},
        {"mouthFunnel", {{"mouthFunnel", 1.0f}}},
    };
    std::vector<Image> images;
    for (const auto& [name, weights] : shapes) {
        auto image = renderShapes(device(), referenceAvatar(), weights, view, kWidth, kHeight);
        ASSERT_TRUE(image) << name << ": " << image.error().message;
        images.push_back(std::move(*image));
    }
    for (std::size_t a = 0; a < images.size(); ++a) {
        for (std::size_t b = a + 1; b < images.size(); ++b) {
            const ImageDifference d = compareImages(images[a], images[b], 16);
            EXPECT_GT(d.fractionOver, 0.03)
                << shapes[a].first << " and " << shapes[b].first << " look alike to the mouth camera ("
                << 100.0 * d.fractionOver << "% of samples differ)";
        }
    }
}

// Every shape the mouth network outputs shows in the mouth camera's image, at the strength the synthetic user
// holds an expression (0.7): a shape the camera cannot see is one no network can learn, and a neutral network
// would call it neutral. (Cheek squint and nose sneer once changed no sample at all.)
TEST_F(HeadsetViews, EveryLowerFaceShapeShowsInTheMouthCamera) {
    ViewSpec view;
    view.kind = ViewKind::Mouth;
    auto neutral = renderShapes(device(), referenceAvatar(), {}, view, kWidth, kHeight);
    ASSERT_TRUE(neutral) << neutral.error().message;
    for (const rig::Blendshape& shape : rig::lowerFace()) {
        auto image =
            renderShapes(device(), referenceAvatar(), {{std::string(shape.name), 0.7f}}, view, kWidth, kHeight);
        ASSERT_TRUE(image) << shape.name << ": " << image.error().message;
        const ImageDifference d = compareImages(*neutral, *image, 8);
        EXPECT_GT(d.fractionOver, kVisibleShare) << shape.name << " at 0.7 changes " << 100.0 * d.fractionOver
                                                 << "% of the mouth camera's samples by more than 8 levels";
    }
}

TEST_F(HeadsetViews, BlinkHidesThePupilFromTheEyeCamera) {
    ViewSpec view;
    view.kind = ViewKind::Eye;
    auto open = renderShapes(device(), referenceAvatar(), {}, view, kWidth, kHeight);
    auto closed = renderShapes(device(), referenceAvatar(), {{"eyeBlinkLeft", 1.0f}}, view, kWidth, kHeight);
    ASSERT_TRUE(open && closed);
    ASSERT_EQ(open->channels, 1u) << "the eye camera is grayscale";
    // The pupil: dark samples around the middle of the image, where the eye camera sees the eye (the
    // background shows further right, past the temple).
    auto darkMiddle = [](const Image& image) {
        std::size_t n = 0;
        for (std::uint32_t y = image.height * 35 / 100; y < image.height * 80 / 100; ++y) {
            for (std::uint32_t x = image.width * 30 / 100; x < image.width * 65 / 100; ++x) {
                n += image.at(x, y) < 40 ? 1 : 0;
            }
        }
        return n;
    };
    const std::size_t pupil = darkMiddle(*open);
    EXPECT_GT(pupil, 10u);
    EXPECT_LT(darkMiddle(*closed), pupil / 10) << "the closed lids should cover the pupil";
}

TEST_F(HeadsetViews, LightingGoesFromARoomToTheLedsAlone) {
    ViewSpec view;
    view.kind = ViewKind::Mouth;
    auto levelAt = [&](float room, float leds) {
        view.lighting = {room, leds};
        auto image = renderShapes(device(), referenceAvatar(), {}, view, kWidth, kHeight);
        EXPECT_TRUE(image) << image.error().message;
        return image ? meanLevel(*image) : 0.0;
    };
    const double bright = levelAt(1.0f, 1.0f), dark = levelAt(0.0f, 1.0f), off = levelAt(0.0f, 0.0f);
    EXPECT_GT(bright, dark + 10.0);
    EXPECT_GT(dark, 30.0) << "the LEDs alone should light the mouth";
    EXPECT_LT(off, 1.0) << "with the room dark and the LEDs off nothing is lit";
}

TEST_F(HeadsetViews, HeadsetCamerasMoveWithTheHeadAndSlip) {
    // In the dark only the headset's LEDs light the face, and they move with the head like the camera: a
    // head rotation leaves the mouth camera's image as it was. Slippage moves camera and LEDs on the head.
    ViewSpec view;
    view.kind = ViewKind::Mouth;
    view.lighting = {0.0f, 1.0f};
    auto still = renderShapes(device(), referenceAvatar(), {}, view, kWidth, kHeight);
    view.pose.rotation = glm::angleAxis(glm::radians(25.0f), glm::normalize(glm::vec3(0.3f, 1.0f, 0.1f)));
    auto turned = renderShapes(device(), referenceAvatar(), {}, view, kWidth, kHeight);
    view.slippage = Slippage::random(4);
    auto slipped = renderShapes(device(), referenceAvatar(), {}, view, kWidth, kHeight);
    ASSERT_TRUE(still && turned && slipped);
    EXPECT_LT(compareImages(*still, *turned, 24).fractionOver, 0.002);
    EXPECT_GT(compareImages(*still, *slipped, 24).fractionOver, 0.01);

    // The front camera is in the room: the same rotation turns the head in its image.
    ViewSpec front;
    auto ahead = renderShapes(device(), referenceAvatar(), {}, front, kWidth, kHeight);
    front.pose.rotation = view.pose.rotation;
    auto aside = renderShapes(device(), referenceAvatar(), {}, front, kWidth, kHeight);
    ASSERT_TRUE(ahead && aside);
    EXPECT_GT(compareImages(*ahead, *aside, 24).fractionOver, 0.05);
}

TEST(Scene, SlippageIsSmallAndReproducible) {
    const Slippage a = Slippage::random(11), b = Slippage::random(11), c = Slippage::random(12);
    EXPECT_EQ(a.rotation, b.rotation);
    EXPECT_EQ(a.translation, b.translation);
    EXPECT_NE(a.rotation, c.rotation);
    for (int axis = 0; axis < 3; ++axis) {
        EXPECT_LE(std::abs(a.rotation[axis]), glm::radians(2.5f));
        EXPECT_LE(std::abs(a.translation[axis]), 0.003f);
    }
}

TEST(Scene, ParsesViewsAndQuaternions) {
    EXPECT_EQ(parseViewKind("mouth").value(), ViewKind::Mouth);
    auto bad = parseViewKind("side");
    ASSERT_FALSE(bad);
    EXPECT_NE(bad.error().message.find("front, mouth or eye"), std::string::npos);
    auto q = parseQuaternion("2,0,0,0");
    ASSERT_TRUE(q) << q.error().message;
    EXPECT_FLOAT_EQ(q->w, 1.0f);
    EXPECT_FALSE(parseQuaternion("1,2,3"));
    EXPECT_FALSE(parseQuaternion("0,0,0,0"));
    EXPECT_FALSE(parseQuaternion("1,x,0,0"));
    EXPECT_EQ(viewDefaults(ViewKind::Eye).width, 320u);
    EXPECT_TRUE(viewDefaults(ViewKind::Eye).infrared);
}

TEST(Window, WithoutADisplayOpeningSaysWhatToDo) {
    // The window itself is tested under xvfb-run (window/window_test.cpp); here there is no display at all.
    const char* display = std::getenv("DISPLAY");
    const char* wayland = std::getenv("WAYLAND_DISPLAY");
    const std::string savedDisplay = display ? display : "", savedWayland = wayland ? wayland : "";
    ::unsetenv("DISPLAY");
    ::unsetenv("WAYLAND_DISPLAY");
    auto window = Window::open("no display", 64, 48);
    if (display) {
        ::setenv("DISPLAY", savedDisplay.c_str(), 1);
    }
    if (wayland) {
        ::setenv("WAYLAND_DISPLAY", savedWayland.c_str(), 1);
    }
    ASSERT_FALSE(window);
    EXPECT_NE(window.error().message.find("xvfb-run"), std::string::npos) << window.error().message;
}

} // namespace
} // namespace vkface::renderer
