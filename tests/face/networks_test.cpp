#include "face/networks.hpp"
#include "rig/rig.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace vkface::face {
namespace {

std::uint64_t weightCount(const graph::Graph& g, const std::string& name) {
    return g.initializers.at(name).elements();
}

TEST(FaceNetworks, PaperMouthNetworkHasThePapersShape) {
    auto g = buildNetwork(NetworkKind::MouthExpression, paperConfig(), 1);
    ASSERT_TRUE(g) << g.error().message;
    ASSERT_EQ(g->inputs.size(), 4u);
    EXPECT_EQ(g->inputs[0].dims, (std::vector<std::int64_t>{1, 3, 58, 65}));
    EXPECT_EQ(g->inputs[1].dims, (std::vector<std::int64_t>{1, 3, 29, 33}));
    // Per frame: 32 x 21 x 25 (large tower) + 32 x 7 x 9 (small tower) = 18816 features; two frames: 37632.
    EXPECT_EQ(weightCount(*g, "fc1.weight"), 1000u * 37632);
    EXPECT_EQ(weightCount(*g, "fc2.weight"), 1000u * 1000);
    EXPECT_EQ(weightCount(*g, "fc3.weight"), 1000u * 50);
    EXPECT_EQ(weightCount(*g, "frame_t.large.conv1.weight"), 32u * 3 * 6 * 6);
    EXPECT_EQ(weightCount(*g, "frame_tk.small.conv2.weight"), 32u * 32 * 6 * 6);
    const auto names = graph::splitNames(g->metadata.at(graph::kMetaOutputNames));
    ASSERT_EQ(names.size(), rig::kLowerFaceCount);
    EXPECT_EQ(names.front(), "jawOpen");
    EXPECT_EQ(g->outputs[0].dims, (std::vector<std::int64_t>{1, 50}));
}

TEST(FaceNetworks, NeutralAndEyeNetworks) {
    auto neutral = buildNetwork(NetworkKind::Neutral, paperConfig(), 2);
    ASSERT_TRUE(neutral);
    EXPECT_EQ(neutral->inputs.size(), 2u);
    EXPECT_EQ(weightCount(*neutral, "fc1.weight"), 1000u * 18816);
    EXPECT_EQ(neutral->outputs[0].dims, (std::vector<std::int64_t>{1, 1}));
    auto eye = buildNetwork(NetworkKind::EyeExpression, paperConfig(), 3);
    ASSERT_TRUE(eye);
    EXPECT_EQ(eye->inputs[0].dims[1], 1) << "the IR eye camera is gray";
    EXPECT_EQ(eye->outputs[0].dims, (std::vector<std::int64_t>{1, 7}));
    const auto names = graph::splitNames(eye->metadata.at(graph::kMetaOutputNames));
    EXPECT_EQ(names.front(), "eyeBlinkLeft");
}

TEST(FaceNetworks, SharedTowersShareWeights) {
    NetworkConfig c = smallConfig();
    c.sharedTowers = true;
    auto g = buildNetwork(NetworkKind::MouthExpression, c, 4);
    ASSERT_TRUE(g);
    EXPECT_TRUE(g->initializers.count("large.conv1.weight"));
    EXPECT_FALSE(g->initializers.count("frame_t.large.conv1.weight"));
    auto separate = buildNetwork(NetworkKind::MouthExpression, smallConfig(), 4);
    EXPECT_LT(g->parameterCount(), separate->parameterCount());
}

TEST(FaceNetworks, ConfigurationTravelsInMetadata) {
    NetworkConfig c = smallConfig();
    c.frameOffset = 5;
    c.sharedTowers = true;
    auto g = buildNetwork(NetworkKind::EyeExpression, c, 5);
    ASSERT_TRUE(g);
    auto back = networkConfig(*g);
    ASSERT_TRUE(back) << back.error().message;
    EXPECT_EQ(back->frameOffset, 5u);
    EXPECT_TRUE(back->sharedTowers);
    EXPECT_EQ(back->conv2Filters, c.conv2Filters);
    EXPECT_EQ(*networkKind(*g), NetworkKind::EyeExpression);
}

TEST(FaceNetworks, ImpossibleConfigurationIsAnError) {
    NetworkConfig c = smallConfig();
    c.kernel = 20;
    auto g = buildNetwork(NetworkKind::MouthExpression, c, 1);
    ASSERT_FALSE(g);
    EXPECT_NE(g.error().message.find("leaves nothing"), std::string::npos) << g.error().message;
    EXPECT_FALSE(configFromJson("{\"preset\": 3}"));
}

// Three convolutions per tower do not fit the shipped 20x18 small input (Figure 15's third row): the error names
// the smallest side that does, and --inputs' sizes are checked before they are taken.
TEST(FaceNetworks, InputSizesForThreeConvolutions) {
    NetworkConfig c = shippedConfig();
    c.convLayers = 3;
    auto g = buildNetwork(NetworkKind::MouthExpression, c, 1);
    ASSERT_FALSE(g);
    EXPECT_NE(g.error().message.find("20x18 input (the small one); each side needs at least 22"), std::string::npos)
        << g.error().message;
    auto refused = setInputSizes(c, "40x35,21x22");
    ASSERT_FALSE(refused);
    EXPECT_NE(refused.error().message.find("at least 22"), std::string::npos) << refused.error().message;
    EXPECT_EQ(c.smallWidth, 20u); // unchanged by a refused size
    for (const char* bad : {"40x35", "40x35,22", "40x35,22x22,1x1", "0x35,22x22", "40x35,22x22x"}) {
        EXPECT_FALSE(setInputSizes(c, bad)) << bad;
    }
    ASSERT_TRUE(setInputSizes(c, "40x35,22x22"));
    g = buildNetwork(NetworkKind::MouthExpression, c, 1);
    ASSERT_TRUE(g) << g.error().message;
    auto back = networkConfig(*g);
    ASSERT_TRUE(back) << back.error().message;
    EXPECT_EQ(back->smallWidth, 22u);
    EXPECT_EQ(back->smallHeight, 22u);
    EXPECT_EQ(back->largeWidth, 40u);
    // Per frame: large 40x35 -> 36x31, pooled 18x15, then 14x11 and 10x7 of 16 filters (1120); small 22x22 ->
    // 18x18, pooled 9x9, then 5x5 and 1x1 of 16 (16). Frames t and t-k: 2 x 1136 features into fc1.
    EXPECT_EQ(g->initializers.at("fc1.weight").dims, (std::vector<std::int64_t>{192, 2272}));
}

// The paper's ablations: 1 to 3 convolutions per tower (Figure 15), expression networks on frame t alone
// (Figure 13); the metadata says which, and models written before these fields read as the paper's towers.
TEST(FaceNetworks, AblationsAreConfigurations) {
    NetworkConfig c = smallConfig();
    c.convLayers = 3;
    c.temporal = false;
    auto g = buildNetwork(NetworkKind::MouthExpression, c, 1);
    ASSERT_TRUE(g) << g.error().message;
    EXPECT_EQ(g->inputs.size(), 2u);
    EXPECT_TRUE(g->initializers.count("frame_t.small.conv3.weight"));
    EXPECT_FALSE(g->initializers.count("frame_tk.large.conv1.weight"));
    auto back = networkConfig(*g);
    ASSERT_TRUE(back);
    EXPECT_EQ(back->convLayers, 3u);
    EXPECT_FALSE(back->temporal);
    c.convLayers = 1;
    c.temporal = true;
    g = buildNetwork(NetworkKind::EyeExpression, c, 1);
    ASSERT_TRUE(g) << g.error().message;
    EXPECT_EQ(g->inputs.size(), 4u);
    EXPECT_FALSE(g->initializers.count("frame_t.large.conv2.weight"));
    c.convLayers = 4;
    EXPECT_FALSE(buildNetwork(NetworkKind::EyeExpression, c, 1));
    nlohmann::json old = nlohmann::json::parse(toJson(smallConfig()));
    old.erase("conv_layers");
    old.erase("temporal");
    auto read = configFromJson(old.dump());
    ASSERT_TRUE(read) << read.error().message;
    EXPECT_EQ(read->convLayers, 2u);
    EXPECT_TRUE(read->temporal);
    EXPECT_TRUE(configByName("shipped"));
}

// The neutral network with the wearer's rest reference: a second pair of towers on frame_t - rest, made in the
// graph from the inputs rest.*; only neutral networks take it, and models written before the field have none.
TEST(FaceNetworks, RestReferenceIsANeutralConfiguration) {
    NetworkConfig c = smallConfig();
    c.rest = true;
    auto g = buildNetwork(NetworkKind::Neutral, c, 1);
    ASSERT_TRUE(g) << g.error().message;
    std::vector<std::string> inputs;
    for (const graph::ValueInfo& v : g->inputs) {
        inputs.push_back(v.name);
    }
    EXPECT_EQ(inputs, (std::vector<std::string>{"frame_t.large", "frame_t.small", "rest.large", "rest.small"}));
    EXPECT_EQ(g->inputs[2].dims, g->inputs[0].dims);
    EXPECT_TRUE(g->initializers.count("rest_diff.large.conv1.weight"));
    EXPECT_TRUE(g->initializers.count("frame_t.small.conv2.weight"));
    EXPECT_EQ(g->initializers.at("rest.negate").values, std::vector<float>{-1.0f});
    const graph::Node* diff = g->producer(restDifference(true));
    ASSERT_NE(diff, nullptr);
    EXPECT_EQ(diff->op, "Add");
    EXPECT_EQ(diff->inputs[0], frameInput(false, true));
    EXPECT_TRUE(usesRest(NetworkKind::Neutral, c));
    EXPECT_EQ(framePairs(NetworkKind::Neutral, c), 2u);
    auto back = networkConfig(*g);
    ASSERT_TRUE(back);
    EXPECT_TRUE(back->rest);
    EXPECT_FALSE(usesRest(NetworkKind::MouthExpression, c));
    const auto mouth = buildNetwork(NetworkKind::MouthExpression, c, 1);
    ASSERT_FALSE(mouth);
    EXPECT_NE(mouth.error().message.find("only the neutral network"), std::string::npos) << mouth.error().message;
    c.sharedTowers = true;
    EXPECT_FALSE(buildNetwork(NetworkKind::Neutral, c, 1));
    nlohmann::json old = nlohmann::json::parse(toJson(smallConfig()));
    old.erase("rest");
    auto read = configFromJson(old.dump());
    ASSERT_TRUE(read) << read.error().message;
    EXPECT_FALSE(read->rest);
    EXPECT_EQ(framePairs(NetworkKind::Neutral, *read), 1u);
}

} // namespace
} // namespace vkface::face
