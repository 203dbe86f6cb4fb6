#include "engine/ops/maxpool2d.hpp"
#include "engine/ops/maxpool2d_backward.hpp"
#include "tests/ops/training_reference.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/ops_harness.hpp"

#include <cmath>

namespace vkface {
namespace {

using ops::MaxPool2dConfig;

struct PoolCase {
    const char* name;
    std::uint32_t batch;
    MaxPool2dConfig config;
    bool reluInput = false; // the ReLU before the pool's gradient fused
    bool texelInput = true; // x and dy read as texels (false: the storage-buffer form)
    std::uint32_t skip = 0; // the op sees items [skip, batch) of the tensors: views at an offset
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
    {"paper_2x2_relu_storage", 3, pool(5, 13, 17, 2, 2, 0, false), true, false},
    {"overlapping_3x3_storage", 2, pool(3, 11, 9, 3, 2, 1, false), false, false},
    {"ceil_mode_3x3_relu_storage", 2, pool(3, 10, 11, 3, 3, 0, true), true, false},
    // An odd item size, so that the views start off any alignment (the texel views' offsets).
    {"paper_2x2_relu_offset", 4, pool(5, 13, 17, 2, 2, 0, false), true, true, 1},
    {"overlapping_3x3_offset_storage", 3, pool(3, 11, 9, 3, 2, 1, false), false, false, 1},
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
    auto op = ops::MaxPool2dBackward::create(device(), c, t.name, t.reluInput, t.texelInput);
    ASSERT_TRUE(op) << op.error().message;
    auto tx = testing::makeTensor(device(), in, x);
    auto tdy = testing::makeTensor(device(), out, dy);
    auto tdx = testing::makePoisoned(device(), in);
    const std::uint32_t n = t.batch - t.skip;
    ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) {
        op->record(r, tx.view().items(t.skip, n), tdy.view().items(t.skip, n), tdx.view().items(t.skip, n));
    }));
    const std::size_t inItem = in.perItem(), outItem = out.perItem();
    const std::vector<float> xs(x.begin() + t.skip * inItem, x.end()), dys(dy.begin() + t.skip * outItem, dy.end());
    testing::Reference ref = testing::maxPoolBackward(c, n, testing::toDouble(xs), testing::toDouble(dys));
    const std::vector<float> got = testing::download(tdx);
    for (std::size_t i = 0; i < t.skip * inItem; ++i) {
        ASSERT_TRUE(std::isnan(got[i])) << "written before the view at " << i;
    }
    EXPECT_MATCHES_REFERENCE(std::span(got).subspan(t.skip * inItem), t.reluInput ? withReluMask(ref, xs) : ref, 1e-6);
}

// The backward's argmax is the forward kernel's: with ties (a constant input) the gradient goes where the
// forward took its value, so each window's gradient lands once.
TEST_P(MaxPool2dBackwardTest, TiesSendEachWindowsGradientOnce) {
    const PoolCase& t = GetParam();
    const MaxPool2dConfig& c = t.config;
    const Shape in = c.inputShape(t.batch), out = c.outputShape(t.batch);
    const std::vector<float> x(in.elements(), 0.25f); // positive: a fused ReLU passes every gradient
    const std::vector<float> dy = testing::randomUniform(out.elements(), -1, 1, 53);
    auto op = ops::MaxPool2dBackward::create(device(), c, t.name, t.reluInput, t.texelInput);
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
