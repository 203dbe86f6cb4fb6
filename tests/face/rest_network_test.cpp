// The neutral network with the rest reference, compiled by the engine, computes what its graph says (the
// double-precision interpreter), at one and two convolutions per tower and at batch 1 and 3. Its difference
// towers run two depths behind the frame's, so a depth's steps are recorded in another order than the plan's
// (those that need a barrier last): storage that two steps of one depth touch must never be shared
// (plan_storage.cpp, computeLifetimes). Before that rule the two-convolution network's difference towers read
// storage another step of their depth had already overwritten.
#include "engine/network.hpp"
#include "face/networks.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/graph_reference.hpp"

#include <gtest/gtest.h>

#include <random>

namespace vkface::face {
namespace {

class RestNetworkTest : public testing::DeviceTest {};

TEST_F(RestNetworkTest, MatchesTheReferenceWhereItsTowersRunAtDifferentDepths) {
    for (const std::uint32_t layers : {1u, 2u}) {
        for (const std::uint32_t batch : {1u, 3u}) {
            SCOPED_TRACE(::testing::Message() << layers << " convolutions, batch " << batch);
            NetworkConfig c = smallConfig();
            c.rest = true;
            c.convLayers = layers;
            const Result<graph::Graph> g = buildNetwork(NetworkKind::Neutral, c, 5);
            ASSERT_TRUE(g) << g.error().message;
            Result<std::unique_ptr<Network>> net = Network::create(device(), *g, NetworkOptions{.batch = batch});
            ASSERT_TRUE(net) << net.error().message;
            std::mt19937 rng(1);
            std::uniform_real_distribution<float> pixel(0.0f, 1.0f);
            std::map<std::string, std::vector<float>> inputs;
            for (const graph::ValueInfo& v : g->inputs) {
                std::uint64_t n = batch;
                for (std::size_t k = 1; k < v.dims.size(); ++k) {
                    n *= static_cast<std::uint64_t>(v.dims[k]);
                }
                std::vector<float>& x = inputs[v.name];
                x.resize(n);
                for (float& e : x) {
                    e = pixel(rng);
                }
                ASSERT_TRUE((*net)->setInput(v.name, x));
            }
            ASSERT_TRUE((*net)->run());
            const Result<std::vector<float>> out = (*net)->readOutput(networkOutput(NetworkKind::Neutral));
            ASSERT_TRUE(out);
            const testing::Reference ref =
                testing::runGraphReference(*g, batch, inputs).at(networkOutput(NetworkKind::Neutral));
            ASSERT_EQ(out->size(), batch);
            for (std::uint32_t i = 0; i < batch; ++i) {
                EXPECT_NEAR((*out)[i], ref.value[i], 1e-4 * (1 + std::abs(ref.value[i]))) << "item " << i;
            }
        }
    }
}

} // namespace
} // namespace vkface::face
