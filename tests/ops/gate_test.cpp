#include "engine/ops/gate.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/ops_harness.hpp"
#include "tests/support/reference.hpp"

#include <algorithm>
#include <cmath>

namespace vkface {
namespace {

testing::Reference gateReference(std::span<const float> z, std::span<const float> e, std::uint32_t count, float alpha,
                                 float beta) {
    testing::Reference r;
    for (std::size_t n = 0; n < z.size(); ++n) {
        const double g = 1.0 / (1.0 + std::exp(-double(alpha) * (double(z[n]) + beta)));
        for (std::uint32_t i = 0; i < count; ++i) {
            const double v = g * std::clamp(double(e[n * count + i]), 0.0, 1.0); // the rig's range
            r.value.push_back(v);
            r.magnitude.push_back(std::abs(v));
        }
    }
    return r;
}

class GateTest : public testing::DeviceTest {};

TEST_F(GateTest, MatchesEquationSixAndControlsChangeWithoutRecording) {
    constexpr std::uint32_t kBatch = 5, kCount = 50;
    const auto z = testing::randomUniform(kBatch, -6.0f, 6.0f, 71);
    // A regression's raw outputs stray outside [0, 1]: the gate clamps them.
    const auto e = testing::randomUniform(kBatch * kCount, -0.4f, 1.4f, 72);
    auto gate = ops::Gate::create(device(), kCount, "gate");
    ASSERT_TRUE(gate) << gate.error().message;
    auto logits = testing::makeTensor(device(), {kBatch, 1, 1, 1}, z);
    auto expression = testing::makeTensor(device(), {kBatch, kCount, 1, 1}, e);
    auto out = testing::makePoisoned(device(), {kBatch, kCount, 1, 1});

    // Record once, run with three settings of alpha and beta.
    auto arena = DescriptorArena::create(device(), "gate test");
    ASSERT_TRUE(arena);
    VkCommandBufferAllocateInfo alloc{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    VkCommandPoolCreateInfo poolInfo{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    poolInfo.queueFamilyIndex = device().queueFamily();
    VkCommandPool pool = VK_NULL_HANDLE;
    ASSERT_EQ(vkCreateCommandPool(device().device(), &poolInfo, nullptr, &pool), VK_SUCCESS);
    UniqueCommandPool poolOwner(device().device(), pool);
    alloc.commandPool = pool;
    alloc.commandBufferCount = 1;
    VkCommandBuffer cmd = VK_NULL_HANDLE;
    ASSERT_EQ(vkAllocateCommandBuffers(device().device(), &alloc, &cmd), VK_SUCCESS);
    VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    ASSERT_EQ(vkBeginCommandBuffer(cmd, &begin), VK_SUCCESS);
    Recorder recorder(device(), cmd, *arena);
    gate->record(recorder, logits.view(), expression.view(), out.view());
    ASSERT_TRUE(recorder.finish());
    ASSERT_EQ(vkEndCommandBuffer(cmd), VK_SUCCESS);
    VkFenceCreateInfo fenceInfo{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    VkFence fence = VK_NULL_HANDLE;
    ASSERT_EQ(vkCreateFence(device().device(), &fenceInfo, nullptr, &fence), VK_SUCCESS);
    UniqueFence fenceOwner(device().device(), fence);

    for (const ops::GateControls controls :
         {ops::GateControls{1.0f, 0.0f}, ops::GateControls{3.0f, -1.5f}, ops::GateControls{0.25f, 2.0f}}) {
        ASSERT_TRUE(gate->setControls(controls));
        VkSubmitInfo submit{VK_STRUCTURE_TYPE_SUBMIT_INFO};
        submit.commandBufferCount = 1;
        submit.pCommandBuffers = &cmd;
        ASSERT_EQ(vkResetFences(device().device(), 1, &fence), VK_SUCCESS);
        ASSERT_TRUE(device().queueSubmit(submit, fence, "gate"));
        ASSERT_TRUE(device().waitFence(fence, "gate"));
        EXPECT_MATCHES_REFERENCE(testing::download(out), gateReference(z, e, kCount, controls.alpha, controls.beta),
                                 1e-5);
    }
}

TEST_F(GateTest, NeutralLogitDampsAndExpressiveLogitPasses) {
    // psi_N is the logit of "expressive": strongly negative on a neutral face, strongly positive otherwise.
    auto gate = ops::Gate::create(device(), 3, "gate");
    ASSERT_TRUE(gate);
    const std::vector<float> z = {-20.0f, 20.0f};
    const std::vector<float> e = {0.8f, 0.5f, 1.0f, 0.8f, 0.5f, 1.0f};
    auto logits = testing::makeTensor(device(), {2, 1, 1, 1}, z);
    auto expression = testing::makeTensor(device(), {2, 3, 1, 1}, e);
    auto out = testing::makePoisoned(device(), {2, 3, 1, 1});
    ASSERT_TRUE(testing::runRecorded(
        device(), [&](Recorder& r) { gate->record(r, logits.view(), expression.view(), out.view()); }));
    const auto y = testing::download(out);
    for (int i = 0; i < 3; ++i) {
        EXPECT_LT(y[i], 1e-6f);
        EXPECT_NEAR(y[3 + i], e[3 + i], 1e-6f);
    }
}

TEST_F(GateTest, NonFiniteControlsAreRejected) {
    auto gate = ops::Gate::create(device(), 3, "gate");
    ASSERT_TRUE(gate);
    EXPECT_FALSE(gate->setControls({std::nanf(""), 0.0f}));
    EXPECT_FALSE(gate->setControls({1.0f, INFINITY}));
    EXPECT_EQ(gate->controls().alpha, 1.0f);
}

} // namespace
} // namespace vkface
