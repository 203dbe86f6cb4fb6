// The fully connected stack of `vkface model fc`: the graph it describes, and the same numbers from the engine
// and from OpenCV DNN (a layer past what one subgroup covers, and one that a subgroup does).
#include "tests/support/device_fixture.hpp"
#include "tests/support/opencv_reference.hpp"
#include "tools/lib/fc_stack.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace vkface::tools {
namespace {

TEST(FullyConnectedStack, HasTheLayersOfItsSizes) {
    auto g = fullyConnectedStack({1539, 45, 7}, 3);
    ASSERT_TRUE(g) << g.error().message;
    ASSERT_EQ(g->inputs.size(), 1u);
    EXPECT_EQ(g->inputs[0].dims, (std::vector<std::int64_t>{1, 1539}));
    ASSERT_EQ(g->outputs.size(), 1u);
    EXPECT_EQ(g->outputs[0].name, "output");
    EXPECT_EQ(g->parameterCount(), 1539u * 45 + 45 + 45u * 7 + 7);
    std::vector<std::string> ops;
    for (const graph::Node& n : g->nodes) {
        ops.push_back(n.op);
    }
    EXPECT_EQ(ops, (std::vector<std::string>{"Gemm", "Relu", "Gemm"}));
    EXPECT_EQ(g->initializers.at("fc1.weight").dims, (std::vector<std::int64_t>{45, 1539}));
    const float bound = 1.0f / std::sqrt(1539.0f);
    for (float v : g->initializers.at("fc1.weight").values) {
        ASSERT_LE(std::abs(v), bound);
    }
    auto again = fullyConnectedStack({1539, 45, 7}, 3);
    ASSERT_TRUE(again);
    EXPECT_EQ(again->initializers.at("fc2.weight").values, g->initializers.at("fc2.weight").values) << "seeded";
}

TEST(FullyConnectedStack, SizesItCannotBuildAreErrors) {
    auto one = fullyConnectedStack({1536}, 1);
    ASSERT_FALSE(one);
    EXPECT_NE(one.error().message.find("at least one layer's outputs"), std::string::npos) << one.error().message;
    auto zero = fullyConnectedStack({1536, 0, 5}, 1);
    ASSERT_FALSE(zero);
    EXPECT_NE(zero.error().message.find("size 1 is 0"), std::string::npos) << zero.error().message;
}

class FullyConnectedStackOpenCv : public testing::DeviceTest {};

TEST_F(FullyConnectedStackOpenCv, MatchesOpenCv) {
    auto g = fullyConnectedStack({1540, 300, 13}, 5);
    ASSERT_TRUE(g) << g.error().message;
    for (Precision precision : {Precision::Fp32, Precision::Int8}) {
        SCOPED_TRACE(precisionInfo(precision).name);
        testing::expectMatchesOpenCv(device(), *g, 2, precisionInfo(precision).relTolerance, 7, precision);
    }
}

} // namespace
} // namespace vkface::tools
