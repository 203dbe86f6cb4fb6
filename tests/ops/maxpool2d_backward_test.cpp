#include "engine/ops/maxpool2d.hpp"
#include "engine/ops/maxpool2d_backward.hpp"
#include "tests/ops/training_reference.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/ops_harness.hpp"

namespace vkface {
namespace {

using ops::MaxPool2dConfig;

struct PoolCase {
    const char* name;
    std::uint32_t batch;
    MaxPool2dConfig config;
    bool reluInput = false; // the ReLU before the pool's gradient fused
};

// The reference of the fused ReLU: the pool's gradient, zero where the pool's input is not positive.
testing::Reference withReluMask(testing::Reference g, std::span<const float> x) {
    for (std::size_t i = 0; i < x.size(); ++i) {
        if (!(x[i] > 0.0f)) {
            g.value[i] = 0.0;
        }
    }
    return g;
}

MaxPool2dConfig pool(std::uint32_t c, std::uint32_t h, std::uint32_t w, std::uint32_t k, std::uint32_t s,
                     std::uint32_t pad, bool ceil) {
    return MaxPool2dConfig{.channels = c,
                           .inHeight = h,
                           .inWidth = w,
                           .kernelH = k,
                           .kernelW = k,
                           .strideH = s,
                           .strideW = s,
                           .padTop = pad,
                           .padLeft = pad,
                           .padBottom = pad,
                           .padRight = pad,
                           .ceilMode = ceil};
}

const PoolCase kCases[] = {
    {"paper_2x2", 3, pool(5, 13, 17, 2, 2, 0, false)},      // the networks' pool; floor mode drops a row and column
    {"overlapping_3x3", 2, pool(3, 11, 9, 3, 2, 1, false)}, // an input in several windows adds their gradients
    {"ceil_mode", 2, pool(4, 7, 10, 2, 2, 0, true)},
    {"paper_2x2_relu", 3, pool(5, 13, 17, 2, 2, 0, false), true},
    {"overlapping_3x3_relu", 2, pool(3, 11, 9, 3, 2, 1, false), true},
    {"ceil_mode_3x3_relu", 2, pool(3, 10, 11, 3, 3, 0, true), true},
};

TEST(MaxPool2dBackwardReference, MatchesFiniteDifferences) {
    for (const PoolCase& t : kCases) {
        const MaxPool2dConfig& c = t.config;
        // Distinct values a step of h cannot reorder: the maximum of each window stays where it is.
        const auto x = testing::toDouble(testing::randomUniform(c.inputShape(t.batch).elements(), -1, 1, 5));
        const auto r = testing::toDouble(testing::randomUniform(c.outputShape(t.batch).elements(), -1, 1, 6));
        const testing::Reference g = testing::maxPoolBackward(c, t.batch, x, r);
        const auto numeric = testing::numericGradient(
            [&](std::span<const double> p) { return testing::dot(r, testing::maxPoolForward(c, t.batch, p)); }, x);
        EXPECT_LE(testing::gradientError(g.value, numeric), 1e-3) << t.name;
    }
}

class MaxPool2dBackwardTest : public testing::DeviceTest, public ::testing::WithParamInterface<PoolCase> {};

TEST_P(MaxPool2dBackwardTest, MatchesReference) {
    const PoolCase& t = GetParam();
    const MaxPool2dConfig& c = t.config;
    const Shape in = c.inputShape(t.batch), out = c.outputShape(t.batch);
    const std::vector<float> x = testing::randomUniform(in.elements(), -1, 1, 51);
    const std::vector<float> dy = testing::randomUniform(out.elements(), -1, 1, 52);
    auto op = ops::MaxPool2dBackward::create(device(), c, t.name, t.reluInput);
    ASSERT_TRUE(op) << op.error().message;
    auto tx = testing::makeTensor(device(), in, x);
    auto tdy = testing::makeTensor(device(), out, dy);
    auto tdx = testing::makePoisoned(device(), in);
    ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) { op->record(r, tx.view(), tdy.view(), tdx.view()); }));
    testing::Reference ref = testing::maxPoolBackward(c, t.batch, testing::toDouble(x), testing::toDouble(dy));
    EXPECT_MATCHES_REFERENCE(testing::download(tdx), t.reluInput ? withReluMask(ref, x) : ref, 1e-6);
}

// The backward's argmax is the forward kernel's: with ties (a constant input) the gradient goes where the
// forward took its value, so each window's gradient lands once.
TEST_P(MaxPool2dBackwardTest, TiesSendEachWindowsGradientOnce) {
    const PoolCase& t = GetParam();
    const MaxPool2dConfig& c = t.config;
    const Shape in = c.inputShape(t.batch), out = c.outputShape(t.batch);
    const std::vector<float> x(in.elements(), 0.25f); // positive: a fused ReLU passes every gradient
    const std::vector<float> dy = testing::randomUniform(out.elements(), -1, 1, 53);
    auto op = ops::MaxPool2dBackward::create(device(), c, t.name, t.reluInput);
    ASSERT_TRUE(op) << op.error().message;
    auto tx = testing::makeTensor(device(), in, x);
    auto tdy = testing::makeTensor(device(), out, dy);
    auto tdx = testing::makePoisoned(device(), in);
    ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) { op->record(r, tx.view(), tdy.view(), tdx.view()); }));
    const std::vector<float> dx = testing::download(tdx);
    double sumDx = 0, sumDy = 0;
    for (float v : dx) {
        sumDx += v;
    }
    for (float v : dy) {
        sumDy += v;
    }
    EXPECT_NEAR(sumDx, sumDy, 1e-4);
    EXPECT_MATCHES_REFERENCE(dx, testing::maxPoolBackward(c, t.batch, testing::toDouble(x), testing::toDouble(dy)),
                             1e-6);
}

INSTANTIATE_TEST_SUITE_P(Shapes, MaxPool2dBackwardTest, ::testing::ValuesIn(kCases),
                         [](const auto& p) { return std::string(p.param.name); });

} // namespace
} // namespace vkface
