#include "train/trainable_network.hpp"

#include "engine/network.hpp"
#include "engine/onnx.hpp"
#include "engine/recorder.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace vkface::train {
namespace {

class TrainableNetworkTest : public vkface::testing::DeviceTest {
protected:
    Result<void> submit(const std::function<void(Recorder&)>& work) {
        VKFACE_ASSIGN(DescriptorArena arena, DescriptorArena::create(device(), "test"));
        Result<void> recorded;
        VKFACE_TRY(device().submitAndWait(
            [&](VkCommandBuffer cmd) {
                Recorder r(device(), cmd, arena);
                work(r);
                recorded = r.finish();
            },
            "test"));
        return recorded;
    }
};

std::vector<float> uniform(std::size_t n, std::uint32_t seed, float lo = 0.0f, float hi = 1.0f) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> dist(lo, hi);
    std::vector<float> v(n);
    for (float& x : v) {
        x = dist(rng);
    }
    return v;
}

face::NetworkConfig tiny(std::uint32_t convLayers, bool temporal, bool rest = false) {
    face::NetworkConfig c = face::smallConfig();
    c.convLayers = convLayers;
    c.temporal = temporal;
    c.rest = rest;
    return c;
}

struct Variant {
    face::NetworkKind kind;
    face::NetworkConfig config;
};

// After some training steps the exported graph, compiled by the engine's inference Network, gives what the
// trainer's own forward gives on the same inputs: the model saved is the model trained.
TEST_F(TrainableNetworkTest, TheExportedModelInfersWhatTheTrainerComputes) {
    vkface::testing::TempDir dir("train_export");
    const Variant variants[] = {{face::NetworkKind::MouthExpression, tiny(2, true)},
                                {face::NetworkKind::Neutral, tiny(1, true)},
                                {face::NetworkKind::Neutral, tiny(2, true, true)},
                                {face::NetworkKind::EyeExpression, tiny(3, false)}};
    for (const Variant& v : variants) {
        SCOPED_TRACE(face::toJson(v.config));
        const std::uint32_t batch = 3;
        Result<graph::Graph> built = face::buildNetwork(v.kind, v.config, 5);
        ASSERT_TRUE(built) << built.error().message;
        Result<std::unique_ptr<TrainableNetwork>> made = TrainableNetwork::create(device(), *built, batch);
        ASSERT_TRUE(made) << made.error().message;
        TrainableNetwork& net = **made;
        std::vector<std::vector<float>> inputs;
        for (std::size_t i = 0; i < net.inputCount(); ++i) {
            inputs.push_back(uniform(net.input(i).shape().elements(), 20 + static_cast<std::uint32_t>(i)));
            ASSERT_TRUE(net.input(i).upload(inputs.back()));
        }
        ASSERT_TRUE(net.target().upload(uniform(net.target().shape().elements(), 7)));
        for (int step = 0; step < 3; ++step) {
            ASSERT_TRUE(submit([&](Recorder& r) {
                net.recordForward(r);
                net.recordBackward(r);
                net.recordUpdate(r, 0.01f);
            }));
        }
        ASSERT_TRUE(submit([&](Recorder& r) { net.recordForward(r); }));
        const Result<std::vector<float>> trained = net.output().download();
        ASSERT_TRUE(trained);
        for (std::size_t i = 2; i < net.inputCount() && v.config.rest; ++i) {
            // The difference towers read frame t - rest.
            ASSERT_NE(net.restDifference(i), nullptr);
            const Result<std::vector<float>> d = net.restDifference(i)->download();
            ASSERT_TRUE(d);
            ASSERT_EQ(d->size(), inputs[i].size());
            for (std::size_t e = 0; e < d->size(); ++e) {
                ASSERT_FLOAT_EQ((*d)[e], inputs[i - 2][e] - inputs[i][e]) << "tower " << i << " element " << e;
            }
        }

        Result<graph::Graph> exported = net.exportGraph();
        ASSERT_TRUE(exported) << exported.error().message;
        EXPECT_NE(exported->initializers.at("fc3.weight").values, built->initializers.at("fc3.weight").values)
            << "training moved the weights";
        ASSERT_TRUE(saveOnnx(*exported, dir / "model.onnx"));
        Result<graph::Graph> loaded = loadOnnx(dir / "model.onnx");
        ASSERT_TRUE(loaded) << loaded.error().message;
        Result<std::unique_ptr<Network>> inference =
            Network::create(device(), std::move(*loaded), NetworkOptions{.batch = batch});
        ASSERT_TRUE(inference) << inference.error().message;
        for (std::size_t i = 0; i < net.inputCount(); ++i) {
            ASSERT_TRUE((*inference)->setInput(net.inputName(i), inputs[i]));
        }
        ASSERT_TRUE((*inference)->run());
        const Result<std::vector<float>> inferred = (*inference)->readOutput(face::networkOutput(v.kind));
        ASSERT_TRUE(inferred) << inferred.error().message;
        ASSERT_EQ(inferred->size(), trained->size());
        for (std::size_t i = 0; i < trained->size(); ++i) {
            EXPECT_NEAR((*inferred)[i], (*trained)[i], 1e-4 + 1e-4 * std::abs((*trained)[i])) << "output " << i;
        }
    }
}

// A small network learns a small batch by heart: the loss falls to near zero (from the recipe's AdaGrad at 0.01).
TEST_F(TrainableNetworkTest, ASmallNetworkOverfitsASmallBatch) {
    for (const auto& [kind, rest] :
         {std::pair{face::NetworkKind::MouthExpression, false}, std::pair{face::NetworkKind::Neutral, false},
          std::pair{face::NetworkKind::Neutral, true}}) {
        SCOPED_TRACE(std::string(face::kindName(kind)) + (rest ? " with the rest reference" : ""));
        face::NetworkConfig c = face::smallConfig();
        c.rest = rest;
        c.conv1Filters = 2;
        c.conv2Filters = 3;
        c.hidden = 32;
        Result<graph::Graph> built = face::buildNetwork(kind, c, 11);
        ASSERT_TRUE(built);
        Result<std::unique_ptr<TrainableNetwork>> made = TrainableNetwork::create(device(), *built, 2);
        ASSERT_TRUE(made) << made.error().message;
        TrainableNetwork& net = **made;
        // Items that differ in brightness as well as in noise, as frames do.
        for (std::size_t i = 0; i < net.inputCount(); ++i) {
            std::vector<float> x = uniform(net.input(i).shape().elements(), 30 + static_cast<std::uint32_t>(i));
            const std::size_t perItem = net.input(i).shape().perItem();
            for (std::size_t e = 0; e < x.size(); ++e) {
                x[e] *= static_cast<float>(e / perItem + 1) / 4.0f;
            }
            ASSERT_TRUE(net.input(i).upload(x));
        }
        std::vector<float> target = uniform(net.target().shape().elements(), 3);
        if (kind == face::NetworkKind::Neutral) {
            for (float& t : target) {
                t = t > 0.5f ? 1.0f : 0.0f;
            }
        }
        ASSERT_TRUE(net.target().upload(target));
        float first = 0, last = 0;
        for (int step = 0; step < 100; ++step) {
            ASSERT_TRUE(submit([&](Recorder& r) {
                net.recordForward(r);
                net.recordBackward(r);
                net.recordUpdate(r, 0.01f);
            }));
            const Result<std::vector<float>> loss = net.loss().download();
            ASSERT_TRUE(loss);
            (step == 0 ? first : last) = (*loss)[0];
        }
        EXPECT_GT(first, 0.1f);
        EXPECT_LT(last, 0.05f * first) << "from " << first;
    }
}

TEST_F(TrainableNetworkTest, AGraphThatIsNotTheConfigurationsIsRefused) {
    Result<graph::Graph> built = face::buildNetwork(face::NetworkKind::MouthExpression, face::smallConfig(), 1);
    ASSERT_TRUE(built);
    built->initializers.erase("fc2.bias");
    const Result<std::unique_ptr<TrainableNetwork>> made = TrainableNetwork::create(device(), *built, 2);
    ASSERT_FALSE(made);
    EXPECT_NE(made.error().message.find("fc2.bias"), std::string::npos) << made.error().message;
}

} // namespace
} // namespace vkface::train
