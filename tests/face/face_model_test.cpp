#include "face/face_model.hpp"
#include "tests/face/random_frame.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/ops_harness.hpp"
#include "tests/support/reference.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>

namespace vkface::face {
namespace {

using testing::randomFrame;

// Preprocesses frames of one camera the way the model does, into the network input tensors (large, small).
// The ops are made once: making one compiles its pipeline.
class Preprocessor {
public:
    Preprocessor(DeviceContext& device, const CameraInput& cam, const NetworkConfig& c, std::uint32_t channels)
        : device_(device)
        , cam_(cam) {
        auto large = ops::Preprocess::create(
            device, {cam.layout.format, c.largeWidth, c.largeHeight, channels, cam.antialias}, "large");
        auto small = ops::Preprocess::create(
            device, {cam.layout.format, c.smallWidth, c.smallHeight, channels, cam.antialias}, "small");
        EXPECT_TRUE(large && small);
        large_.emplace(std::move(*large));
        small_.emplace(std::move(*small));
    }

    std::pair<Tensor, Tensor> operator()(const std::vector<std::uint8_t>& bytes) {
        auto frame = Buffer::create(device_, (bytes.size() + 3) / 4 * 4, kStorageUsage, MemoryUse::Device, "frame");
        EXPECT_TRUE(frame);
        EXPECT_TRUE(uploadBytes(device_, *frame, 0, std::as_bytes(std::span(bytes))));
        Tensor a = testing::makePoisoned(device_, large_->outputShape());
        Tensor b = testing::makePoisoned(device_, small_->outputShape());
        EXPECT_TRUE(testing::runRecorded(device_, [&](Recorder& r) {
            large_->record(r, frame->handle(), cam_.layout, cam_.crop, cam_.normalization, a.view());
            small_->record(r, frame->handle(), cam_.layout, cam_.crop, cam_.normalization, b.view());
        }));
        return {std::move(a), std::move(b)};
    }

private:
    DeviceContext& device_;
    CameraInput cam_;
    std::optional<ops::Preprocess> large_, small_;
};

// The network run on freshly preprocessed frames t and t-k (no ring). Built once and given each frame's inputs
// anew: building a network compiles its pipelines, which is most of the time this test would take otherwise.
std::vector<float> runFresh(Network& net, const std::pair<Tensor, Tensor>& now,
                            const std::pair<Tensor, Tensor>* before) {
    EXPECT_TRUE(net.setInput(frameInput(false, true), testing::download(now.first)));
    EXPECT_TRUE(net.setInput(frameInput(false, false), testing::download(now.second)));
    if (before) {
        EXPECT_TRUE(net.setInput(frameInput(true, true), testing::download(before->first)));
        EXPECT_TRUE(net.setInput(frameInput(true, false), testing::download(before->second)));
    }
    EXPECT_TRUE(net.run());
    return net.readOutput(net.outputName(0)).value();
}

class FaceModelRing : public testing::DeviceTest, public ::testing::WithParamInterface<bool> {};

// Frame t through the ring equals frames t and t-k fed fresh, for every t from the first frame on; with
// shared towers, a tower output reused k frames later equals the whole network run on both frames.
TEST_P(FaceModelRing, RingMatchesFreshFrames) {
    NetworkConfig config = smallConfig();
    config.sharedTowers = GetParam();
    auto networks = buildFaceNetworks(config, 11);
    ASSERT_TRUE(networks) << networks.error().message;
    FaceModelOptions options;
    options.mouth.layout = {ops::PixelFormat::Rgb8, 97, 61, 0, 0};
    options.mouth.crop = {4, 3, 88, 55};
    options.eye.layout = {ops::PixelFormat::Gray8, 51, 37, 0, 0};
    options.gate = {1.5f, 0.25f};
    auto model = FaceModel::create(device(), *networks, options);
    ASSERT_TRUE(model) << model.error().message;

    auto freshMouthNet = Network::create(device(), networks->mouth, {});
    auto freshNeutralNet = Network::create(device(), networks->neutral, {});
    auto freshEyeNet = Network::create(device(), networks->eye, {});
    ASSERT_TRUE(freshMouthNet && freshNeutralNet && freshEyeNet);

    Preprocessor preprocessMouth(device(), options.mouth, config, 3), preprocessEye(device(), options.eye, config, 1);

    std::vector<std::pair<Tensor, Tensor>> mouthInputs, eyeInputs;
    const std::uint32_t k = config.frameOffset;
    for (std::uint32_t t = 0; t < 2 * k + 2; ++t) {
        const auto mouth = randomFrame(options.mouth.layout, 100 + t);
        const auto eye = randomFrame(options.eye.layout, 200 + t);
        ASSERT_TRUE((*model)->setFrames(mouth, eye));
        ASSERT_TRUE((*model)->step());
        mouthInputs.push_back(preprocessMouth(mouth));
        eyeInputs.push_back(preprocessEye(eye));
        const std::uint32_t before = t >= k ? t - k : 0;

        const auto expression = (*model)->readExpression().value();
        const auto freshMouth = runFresh(**freshMouthNet, mouthInputs[t], &mouthInputs[before]);
        const auto freshLogit = runFresh(**freshNeutralNet, mouthInputs[t], nullptr);
        const auto freshEye = runFresh(**freshEyeNet, eyeInputs[t], &eyeInputs[before]);
        const auto weights = (*model)->readWeights().value();
        ASSERT_EQ(weights.size(), 57u);
        for (std::size_t i = 0; i < 50; ++i) {
            ASSERT_NEAR(expression[i], freshMouth[i], 1e-5 * (1 + std::abs(freshMouth[i]))) << "frame " << t;
        }
        ASSERT_NEAR((*model)->readLogit().value(), freshLogit[0], 1e-5 * (1 + std::abs(freshLogit[0])));
        const double gate = 1.0 / (1.0 + std::exp(-1.5 * (double(freshLogit[0]) + 0.25)));
        for (std::size_t i = 0; i < 50; ++i) {
            ASSERT_NEAR(weights[i], gate * std::clamp(freshMouth[i], 0.0f, 1.0f), 1e-5) << "gated " << i;
        }
        for (std::size_t i = 0; i < 7; ++i) {
            ASSERT_NEAR(weights[50 + i], std::clamp(freshEye[i], 0.0f, 1.0f), 1e-5) << "eye " << i;
        }
    }
}

INSTANTIATE_TEST_SUITE_P(Towers, FaceModelRing, ::testing::Values(false, true),
                         [](const auto& p) { return p.param ? std::string("shared") : std::string("separate"); });

class FaceModelSteps : public testing::DeviceTest {};

// The two cameras' steps, each its own submission, compute what the one-submission step does; an eye step
// alone leaves the mouth's weights as they were; a reset history takes the next frame as its I^(t-k) too.
TEST_F(FaceModelSteps, SeparateStepsAndHistoryReset) {
    const NetworkConfig config = smallConfig();
    auto networks = buildFaceNetworks(config, 13);
    ASSERT_TRUE(networks) << networks.error().message;
    FaceModelOptions options;
    options.mouth.layout = {ops::PixelFormat::Rgb8, 97, 61, 0, 0};
    options.eye.layout = {ops::PixelFormat::Gray8, 51, 37, 0, 0};
    auto together = FaceModel::create(device(), *networks, options);
    auto apart = FaceModel::create(device(), *networks, options);
    ASSERT_TRUE(together && apart);
    FaceModel& a = **together;
    FaceModel& b = **apart;
    const std::uint32_t k = config.frameOffset;
    for (std::uint32_t t = 0; t < k + 2; ++t) {
        const auto mouth = randomFrame(options.mouth.layout, 300 + t);
        const auto eye = randomFrame(options.eye.layout, 400 + t);
        ASSERT_TRUE(a.setFrames(mouth, eye));
        ASSERT_TRUE(a.step());
        ASSERT_TRUE(b.setMouthFrame(mouth));
        ASSERT_TRUE(b.stepMouth());
        ASSERT_TRUE(b.setEyeFrame(eye));
        ASSERT_TRUE(b.stepEye());
        const auto wa = a.readWeights().value();
        const auto wb = b.readWeights().value();
        // The mouth step's own copy: its weights and logit, the eye's part as of before this eye step.
        const FaceModel::MouthOutput out = b.mouthOutput();
        ASSERT_EQ(out.weights.size(), 57u);
        EXPECT_EQ(out.logit, b.readLogit().value());
        EXPECT_EQ(a.mouthOutput().logit, a.readLogit().value());
        for (std::size_t i = 0; i < 50; ++i) {
            ASSERT_EQ(out.weights[i], wb[i]) << "frame " << t << " weight " << i;
        }
        for (std::size_t i = 0; i < 57; ++i) {
            ASSERT_EQ(a.mouthOutput().weights[i], wa[i]) << "frame " << t << " weight " << i;
        }
        // The eye step's own copy of its part, by either kind of step.
        for (std::size_t i = 0; i < 7; ++i) {
            ASSERT_EQ(b.eyeOutput()[i], wb[50 + i]) << "frame " << t << " eye weight " << i;
            ASSERT_EQ(a.eyeOutput()[i], wa[50 + i]) << "frame " << t << " eye weight " << i;
        }
        ASSERT_EQ(wa.size(), wb.size());
        for (std::size_t i = 0; i < wa.size(); ++i) {
            ASSERT_NEAR(wa[i], wb[i], 1e-6 * (1 + std::abs(wa[i]))) << "frame " << t << " weight " << i;
        }
    }
    EXPECT_EQ(b.framesRun(), std::uint64_t(k + 2));
    EXPECT_EQ(b.eyeFramesRun(), std::uint64_t(k + 2));

    const auto before = b.readWeights().value();
    ASSERT_TRUE(b.setEyeFrame(randomFrame(options.eye.layout, 500)));
    ASSERT_TRUE(b.stepEye());
    const auto after = b.readWeights().value();
    for (std::size_t i = 0; i < 50; ++i) {
        ASSERT_EQ(before[i], after[i]) << "mouth weight " << i << " changed by an eye step";
    }
    for (std::size_t i = 0; i < 7; ++i) {
        ASSERT_EQ(b.eyeOutput()[i], after[50 + i]) << "eye weight " << i;
    }
    EXPECT_NE(std::vector<float>(before.begin() + 50, before.end()),
              std::vector<float>(after.begin() + 50, after.end()));
    EXPECT_EQ(b.framesRun(), std::uint64_t(k + 2));
    EXPECT_EQ(b.eyeFramesRun(), std::uint64_t(k + 3));

    // Without the reset, I^(t-k) is an earlier frame; with it, the frame itself, in the mouth's ring only.
    auto inputs = [&](NetworkKind kind) { return b.readNetworkInputs(kind).value(); };
    ASSERT_NE(inputs(NetworkKind::MouthExpression)[frameInput(true, true)],
              inputs(NetworkKind::MouthExpression)[frameInput(false, true)]);
    b.resetHistory(FaceModel::Camera::Mouth);
    EXPECT_FALSE(b.readNetworkInputs(NetworkKind::MouthExpression)); // nothing run since the reset
    ASSERT_TRUE(b.setMouthFrame(randomFrame(options.mouth.layout, 600)));
    ASSERT_TRUE(b.stepMouth());
    auto mouth = inputs(NetworkKind::MouthExpression);
    EXPECT_EQ(mouth[frameInput(true, true)], mouth[frameInput(false, true)]);
    EXPECT_EQ(mouth[frameInput(true, false)], mouth[frameInput(false, false)]);
    auto eye = inputs(NetworkKind::EyeExpression);
    EXPECT_NE(eye[frameInput(true, true)], eye[frameInput(false, true)]);
    // The next frames take the reset frame as their I^(t-k) until k frames have passed.
    ASSERT_TRUE(b.setMouthFrame(randomFrame(options.mouth.layout, 601)));
    ASSERT_TRUE(b.stepMouth());
    EXPECT_EQ(inputs(NetworkKind::MouthExpression)[frameInput(true, true)], mouth[frameInput(false, true)]);
}

class FaceModelErrors : public testing::DeviceTest {};

TEST_F(FaceModelErrors, WrongNetworkInASlotIsAnError) {
    auto networks = buildFaceNetworks(smallConfig(), 1);
    ASSERT_TRUE(networks);
    std::swap(networks->mouth, networks->eye);
    auto model = FaceModel::create(device(), *networks, {});
    ASSERT_FALSE(model);
    EXPECT_NE(model.error().message.find("mouth network slot was given a eye network"), std::string::npos)
        << model.error().message;
}

TEST_F(FaceModelErrors, ShortFrameIsAnErrorAndMemoryIsSteady) {
    auto networks = buildFaceNetworks(smallConfig(), 2);
    ASSERT_TRUE(networks);
    FaceModelOptions options;
    options.mouth.layout = {ops::PixelFormat::Rgb8, 64, 48, 0, 0};
    options.eye.layout = {ops::PixelFormat::Gray8, 40, 30, 0, 0};
    auto model = FaceModel::create(device(), *networks, options);
    ASSERT_TRUE(model) << model.error().message;
    const std::vector<std::uint8_t> mouth(64 * 48 * 3, 90), eye(40 * 30, 40), shortEye(100, 0);
    auto bad = (*model)->setFrames(mouth, shortEye);
    ASSERT_FALSE(bad);
    EXPECT_NE(bad.error().message.find("the eye frame has 100 bytes"), std::string::npos) << bad.error().message;
    ASSERT_TRUE((*model)->setFrames(mouth, eye));
    ASSERT_TRUE((*model)->step());
    const MemoryStats before = device().memoryStats();
    for (int i = 0; i < 100; ++i) {
        ASSERT_TRUE((*model)->step());
    }
    EXPECT_EQ(device().memoryStats().currentBytes, before.currentBytes);
    EXPECT_EQ((*model)->framesRun(), 101u);
    EXPECT_GT((*model)->memory().total(), 0u);
}

} // namespace
} // namespace vkface::face
