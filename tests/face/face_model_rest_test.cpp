// The wearer's rest reference in the face model: the device's reference follows the host's rule
// (face/rest_reference.hpp) on the frames the model preprocessed and the logits its neutral network gave, by each
// kind of step; the neutral network reads it; histories and long runs without a move restart it.
#include "face/face_model.hpp"
#include "tests/face/random_frame.hpp"
#include "tests/support/device_fixture.hpp"

#include <cmath>

namespace vkface::face {
namespace {

using testing::randomFrame;

FaceNetworks restNetworks(std::uint32_t seed, const NetworkConfig& neutral) {
    auto n = buildFaceNetworks(smallConfig(), seed);
    EXPECT_TRUE(n) << n.error().message;
    NetworkConfig c = neutral;
    c.rest = true;
    auto rest = buildNetwork(NetworkKind::Neutral, c, seed + 1);
    EXPECT_TRUE(rest) << rest.error().message;
    n->neutral = std::move(*rest);
    return std::move(*n);
}

FaceModelOptions restOptions(const RestReferenceOptions& rest) {
    FaceModelOptions o;
    o.mouth.layout = {ops::PixelFormat::Rgb8, 97, 61, 0, 0};
    o.mouth.crop = {4, 3, 88, 55};
    o.eye.layout = {ops::PixelFormat::Gray8, 51, 37, 0, 0};
    o.rest = rest;
    return o;
}

// The host's rule on both scales (rest.large, rest.small).
struct HostRest {
    RestReferenceOptions options;
    RestReferenceState state;
    std::map<std::string, std::vector<float>> reference;

    // Before the network: frames by input name (frame_t.*); `first`: a history's first frame.
    void start(std::map<std::string, std::vector<float>>& frames, bool first) {
        if (!state.restart && !first) {
            return;
        }
        for (const bool large : {true, false}) {
            std::vector<float>& r = reference[restInput(large)];
            r.resize(frames[frameInput(false, large)].size());
            startRestReference(r, frames[frameInput(false, large)]);
        }
        state.restart = false;
        state.still = 0;
    }
    void move(std::map<std::string, std::vector<float>>& frames, float logit) {
        if (calledNeutral(logit, options)) {
            for (const bool large : {true, false}) {
                moveRestReference(reference[restInput(large)], frames[frameInput(false, large)], options);
            }
        }
        advanceRestState(logit, options, state);
    }
};

void expectNear(const std::map<std::string, std::vector<float>>& device,
                const std::map<std::string, std::vector<float>>& host, const std::string& what) {
    for (const auto& [name, values] : host) {
        const std::vector<float>& d = device.at(name);
        ASSERT_EQ(d.size(), values.size()) << what << ", " << name;
        for (std::size_t i = 0; i < d.size(); ++i) {
            ASSERT_NEAR(d[i], values[i], 1e-5 * (1 + std::abs(values[i]))) << what << ", " << name << "[" << i << "]";
        }
    }
}

enum class Path { Both, Separate, EyeApart };

class FaceModelRest : public testing::DeviceTest, public ::testing::WithParamInterface<Path> {};

// Frame by frame, with the threshold set so that some frames are called neutral, some not, and some as the
// logit says: the neutral network's logit is the one it gives on frame t and the host's reference, and the
// device's reference after the step is the host's rule applied to it. A reset history restarts it.
TEST_P(FaceModelRest, ReferenceFollowsTheHostRule) {
    std::unique_ptr<DeviceContext> eyePath; // destroyed after the model made on it
    FaceModelOptions options = restOptions({.rate = 0.25f, .threshold = 0.0f, .restartAfter = 0});
    if (GetParam() == Path::EyeApart) {
        auto opened = device().openSecondPath();
        ASSERT_TRUE(opened) << opened.error().message;
        eyePath = std::move(*opened);
        options.eyeDevice = eyePath.get();
    }
    const FaceNetworks networks = restNetworks(41, smallConfig());
    auto created = FaceModel::create(device(), networks, options);
    ASSERT_TRUE(created) << created.error().message;
    FaceModel& model = **created;
    ASSERT_TRUE(model.usesRestReference());
    EXPECT_FALSE(model.readRestReference()); // nothing run yet
    auto fresh = Network::create(device(), networks.neutral, {});
    ASSERT_TRUE(fresh) << fresh.error().message;

    HostRest host{options.rest, {}, {}};
    auto step = [&](std::uint32_t seed) {
        const auto mouth = randomFrame(options.mouth.layout, seed), eye = randomFrame(options.eye.layout, seed + 50);
        if (GetParam() == Path::Separate) {
            ASSERT_TRUE(model.setMouthFrame(mouth));
            ASSERT_TRUE(model.stepMouth());
            ASSERT_TRUE(model.setEyeFrame(eye));
            ASSERT_TRUE(model.stepEye());
        } else {
            ASSERT_TRUE(model.setFrames(mouth, eye));
            ASSERT_TRUE(model.step());
        }
    };
    std::size_t moved = 0, kept = 0;
    for (std::uint32_t t = 0; t < 7; ++t) {
        const std::string what = "frame " + std::to_string(t);
        // Every frame neutral, none, then as the logit says.
        const float threshold = t % 3 == 0 ? -1e9f : t % 3 == 1 ? 1e9f : 0.0f;
        host.options.threshold = threshold;
        RestReferenceOptions rest = options.rest;
        rest.threshold = threshold;
        ASSERT_TRUE(model.setRest(rest));
        const auto before = host.reference;
        step(1000 + t);
        auto frames = model.readNetworkInputs(NetworkKind::Neutral).value();
        host.start(frames, t == 0);
        expectNear(frames, host.reference, what + ", as the network read it");
        // The network read frame t and the reference as started: the same logit from those inputs afresh.
        for (const bool large : {true, false}) {
            ASSERT_TRUE((*fresh)->setInput(frameInput(false, large), frames[frameInput(false, large)]));
            ASSERT_TRUE((*fresh)->setInput(restInput(large), host.reference[restInput(large)]));
        }
        ASSERT_TRUE((*fresh)->run());
        const float logit = model.mouthOutput().logit;
        const float freshLogit = (*fresh)->readOutput(networkOutput(NetworkKind::Neutral)).value()[0];
        ASSERT_NEAR(logit, freshLogit, 1e-5 * (1 + std::abs(freshLogit))) << what;
        host.move(frames, logit);
        const auto device = model.readRestReference().value();
        ASSERT_EQ(device.size(), 2u);
        expectNear(device, host.reference, what);
        if (t > 0) {
            const bool neutral = calledNeutral(logit, host.options);
            (neutral ? moved : kept) += 1;
            // A move changes the reference; otherwise it is exactly what it was.
            EXPECT_EQ(device.at(restInput(true)) == before.at(restInput(true)), !neutral) << what;
        }
    }
    EXPECT_GE(moved, 2u);
    EXPECT_GE(kept, 2u);

    // A reset history starts the reference again from its first frame, called neutral or not.
    ASSERT_TRUE(model.setRest({.rate = 0.25f, .threshold = 1e9f, .restartAfter = 0}));
    model.resetHistory(FaceModel::Camera::Mouth);
    step(2000);
    auto frames = model.readNetworkInputs(NetworkKind::Neutral).value();
    const auto device = model.readRestReference().value();
    for (const bool large : {true, false}) {
        EXPECT_EQ(device.at(restInput(large)), frames[frameInput(false, large)]);
        EXPECT_EQ(frames[restInput(large)], frames[frameInput(false, large)]);
    }
}

INSTANTIATE_TEST_SUITE_P(Steps, FaceModelRest, ::testing::Values(Path::Both, Path::Separate, Path::EyeApart),
                         [](const auto& p) {
                             return p.param == Path::Both       ? std::string("both")
                                    : p.param == Path::Separate ? std::string("separate")
                                                                : std::string("eye_apart");
                         });

class FaceModelRestRules : public testing::DeviceTest {};

// With nothing called neutral, restartAfter frames without a move start the reference again: frames 0, 3, 6.
TEST_F(FaceModelRestRules, FramesWithoutAMoveRestartIt) {
    const FaceModelOptions options = restOptions({.rate = 0.5f, .threshold = 1e9f, .restartAfter = 3});
    auto model = FaceModel::create(device(), restNetworks(43, smallConfig()), options);
    ASSERT_TRUE(model) << model.error().message;
    std::map<std::string, std::vector<float>> started;
    for (std::uint32_t t = 0; t < 8; ++t) {
        ASSERT_TRUE((*model)->setMouthFrame(randomFrame(options.mouth.layout, 3000 + t)));
        ASSERT_TRUE((*model)->stepMouth());
        auto frames = (*model)->readNetworkInputs(NetworkKind::Neutral).value();
        if (t % 3 == 0) {
            started = {{restInput(true), frames[frameInput(false, true)]},
                       {restInput(false), frames[frameInput(false, false)]}};
        } else {
            ASSERT_NE(started[restInput(true)], frames[frameInput(false, true)]);
        }
        EXPECT_EQ((*model)->readRestReference().value(), started) << "frame " << t;
        EXPECT_EQ(frames[restInput(true)], started[restInput(true)]) << "frame " << t;
    }
}

// A mouth network with shared towers keeps the mouth's preprocessed frame elsewhere; the reference is the same.
TEST_F(FaceModelRestRules, SharedMouthTowersGiveTheSameReference) {
    const FaceModelOptions options = restOptions({.rate = 0.5f, .threshold = -1e9f, .restartAfter = 0});
    FaceNetworks separate = restNetworks(47, smallConfig());
    NetworkConfig shared = smallConfig();
    shared.sharedTowers = true;
    FaceNetworks withShared = separate;
    auto mouth = buildNetwork(NetworkKind::MouthExpression, shared, 47);
    ASSERT_TRUE(mouth) << mouth.error().message;
    withShared.mouth = std::move(*mouth);
    auto a = FaceModel::create(device(), separate, options);
    auto b = FaceModel::create(device(), withShared, options);
    ASSERT_TRUE(a && b);
    ASSERT_TRUE((*b)->sharedTowers());
    for (std::uint32_t t = 0; t < 3; ++t) {
        for (auto* m : {&*a, &*b}) {
            ASSERT_TRUE((*m)->setMouthFrame(randomFrame(options.mouth.layout, 4000 + t)));
            ASSERT_TRUE((*m)->stepMouth());
        }
        EXPECT_EQ((*a)->mouthOutput().logit, (*b)->mouthOutput().logit) << "frame " << t;
        EXPECT_EQ((*a)->readRestReference().value(), (*b)->readRestReference().value()) << "frame " << t;
    }
}

TEST_F(FaceModelRestRules, MemoryAndErrors) {
    const FaceModelOptions options = restOptions({});
    auto rest = FaceModel::create(device(), restNetworks(53, smallConfig()), options);
    ASSERT_TRUE(rest) << rest.error().message;
    auto plainNetworks = buildFaceNetworks(smallConfig(), 53);
    ASSERT_TRUE(plainNetworks);
    auto plain = FaceModel::create(device(), *plainNetworks, options);
    ASSERT_TRUE(plain) << plain.error().message;
    // The running reference and the network's copy at both scales (3 channels each), and the controls.
    const NetworkConfig c = smallConfig();
    const std::uint64_t floats = 3ull * (c.largeWidth * c.largeHeight + c.smallWidth * c.smallHeight);
    EXPECT_GE((*rest)->memory().rest, 2 * floats * 4);
    EXPECT_LE((*rest)->memory().rest, 2 * floats * 4 + 1024);
    EXPECT_EQ((*plain)->memory().rest, 0u);
    EXPECT_FALSE((*plain)->usesRestReference());
    ASSERT_TRUE((*plain)->setMouthFrame(randomFrame(options.mouth.layout, 1)));
    ASSERT_TRUE((*plain)->stepMouth());
    auto none = (*plain)->readRestReference();
    ASSERT_FALSE(none);
    EXPECT_NE(none.error().message.find("takes no rest reference"), std::string::npos) << none.error().message;

    // A rest neutral network on other input sizes than the mouth network's.
    NetworkConfig other = smallConfig();
    ASSERT_TRUE(setInputSizes(other, "40x35,20x18"));
    auto mismatched = FaceModel::create(device(), restNetworks(59, other), options);
    ASSERT_FALSE(mismatched);
    EXPECT_NE(mismatched.error().message.find("must take the mouth network's input sizes"), std::string::npos)
        << mismatched.error().message;

    // A graph with rest.* whose metadata says rest off: nothing would bind them.
    FaceNetworks untold = restNetworks(67, smallConfig());
    untold.neutral.metadata[graph::kMetaConfig] = toJson(smallConfig());
    auto unbound = FaceModel::create(device(), untold, options);
    ASSERT_FALSE(unbound);
    EXPECT_NE(unbound.error().message.find("takes rest.large but its configuration says"), std::string::npos)
        << unbound.error().message;

    // A rule out of range.
    auto bad = FaceModel::create(device(), restNetworks(61, smallConfig()), restOptions({.rate = 2.0f}));
    ASSERT_FALSE(bad);
    EXPECT_NE(bad.error().message.find("rate must be a number in [0, 1]"), std::string::npos) << bad.error().message;
    EXPECT_FALSE((*rest)->setRest({.threshold = NAN}));
}

} // namespace
} // namespace vkface::face
