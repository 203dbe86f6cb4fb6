// The eye's step on a submission path of its own (a second queue, or on lavapipe a second device) computes
// what it computes on the model's device, and its weights reach the weight buffer the renderer reads at the
// next mouth step.
#include "face/face_model.hpp"
#include "tests/face/random_frame.hpp"
#include "tests/support/device_fixture.hpp"

#include <cmath>
#include <random>

namespace vkface::face {
namespace {

using testing::randomFrame;

void expectNear(const std::vector<float>& a, const std::vector<float>& b, const std::string& what) {
    ASSERT_EQ(a.size(), b.size()) << what;
    for (std::size_t i = 0; i < a.size(); ++i) {
        ASSERT_NEAR(a[i], b[i], 1e-6 * (1 + std::abs(a[i]))) << what << ", weight " << i;
    }
}

class FaceModelEyeApart : public testing::DeviceTest {};

TEST_F(FaceModelEyeApart, SameWeightsAsOnTheModelsDevice) {
    auto eyePath = device().openSecondPath(); // destroyed after the model made on it
    ASSERT_TRUE(eyePath) << eyePath.error().message;
    const NetworkConfig config = smallConfig(); // (shared towers make the eye's towers there the same way)
    auto networks = buildFaceNetworks(config, 29);
    ASSERT_TRUE(networks) << networks.error().message;
    FaceModelOptions options;
    options.mouth.layout = {ops::PixelFormat::Rgb8, 97, 61, 0, 0};
    options.eye.layout = {ops::PixelFormat::Gray8, 51, 37, 0, 0};
    auto shared = FaceModel::create(device(), *networks, options);
    options.eyeDevice = eyePath->get();
    auto apart = FaceModel::create(device(), *networks, options);
    ASSERT_TRUE(shared) << shared.error().message;
    ASSERT_TRUE(apart) << apart.error().message;
    FaceModel& s = **shared;
    FaceModel& a = **apart;
    EXPECT_FALSE(s.eyeApart());
    EXPECT_TRUE(a.eyeApart());

    const std::uint32_t k = config.frameOffset;
    std::array<float, 7> previousEye{}, firstEye{};
    for (std::uint32_t t = 0; t < k + 3; ++t) {
        const auto mouth = randomFrame(options.mouth.layout, 700 + t);
        const auto eye = randomFrame(options.eye.layout, 800 + t);
        for (FaceModel* m : {&s, &a}) {
            ASSERT_TRUE(m->setEyeFrame(eye));
            ASSERT_TRUE(m->stepEye());
        }
        const std::string frame = "frame " + std::to_string(t);
        // The eye's own copy, the sinks' source, is the same at once.
        const std::array<float, 7> se = s.eyeOutput(), ae = a.eyeOutput();
        expectNear(std::vector<float>(se.begin(), se.end()), std::vector<float>(ae.begin(), ae.end()),
                   frame + ", eye step");
        // Apart, the weight buffer keeps the eye's part of the last mouth step until the next one (before the
        // first, it holds nothing yet).
        if (t > 0) {
            const auto before = a.readWeights().value();
            expectNear(std::vector<float>(before.begin() + 50, before.end()),
                       std::vector<float>(previousEye.begin(), previousEye.end()), frame + ", before the mouth step");
        }
        previousEye = ae;
        if (t == 0) {
            firstEye = previousEye;
        }
        for (FaceModel* m : {&s, &a}) {
            ASSERT_TRUE(m->setMouthFrame(mouth));
            ASSERT_TRUE(m->stepMouth());
        }
        expectNear(s.readWeights().value(), a.readWeights().value(), frame + ", weight buffer");
        expectNear(s.mouthOutput().weights, a.mouthOutput().weights, frame + ", mouth step's copy");
        EXPECT_EQ(s.mouthOutput().logit, a.mouthOutput().logit) << frame;
    }
    // Different eye frames gave different eye weights: the comparisons above saw the networks run.
    EXPECT_NE(firstEye, previousEye);

    // step() on both cameras: the eye first, so that the buffer has this frame's eye weights.
    const auto mouth = randomFrame(options.mouth.layout, 900), eye = randomFrame(options.eye.layout, 901);
    for (FaceModel* m : {&s, &a}) {
        ASSERT_TRUE(m->setFrames(mouth, eye));
        ASSERT_TRUE(m->step());
    }
    expectNear(s.readWeights().value(), a.readWeights().value(), "step()");
    EXPECT_EQ(a.framesRun(), std::uint64_t(k + 4));
    EXPECT_EQ(a.eyeFramesRun(), std::uint64_t(k + 4));
    // The eye network's inputs, read back from the eye's own device.
    EXPECT_EQ(s.readNetworkInputs(NetworkKind::EyeExpression).value(),
              a.readNetworkInputs(NetworkKind::EyeExpression).value());
    // Apart, the eye's network output and the upload into the weight buffer are buffers of their own.
    EXPECT_GT(a.memory().total(), s.memory().total());
}

} // namespace
} // namespace vkface::face
