#include "engine/ops/conv2d_backward.hpp"
#include "tests/ops/training_reference.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/ops_harness.hpp"

#include <fmt/format.h>

namespace vkface {
namespace {

using ops::Conv2dBackward;
using ops::Conv2dConfig;

struct ConvCase {
    const char* name;
    std::uint32_t batch;
    Conv2dConfig config;
};

Conv2dConfig conv(std::uint32_t ci, std::uint32_t h, std::uint32_t w, std::uint32_t co, std::uint32_t kh,
                  std::uint32_t kw, std::uint32_t sh, std::uint32_t sw, std::uint32_t pt, std::uint32_t pl,
                  std::uint32_t pb, std::uint32_t pr) {
    return Conv2dConfig{.inChannels = ci,
                        .inHeight = h,
                        .inWidth = w,
                        .outChannels = co,
                        .kernelH = kh,
                        .kernelW = kw,
                        .strideH = sh,
                        .strideW = sw,
                        .padTop = pt,
                        .padLeft = pl,
                        .padBottom = pb,
                        .padRight = pr};
}

// The CPU reference's gradients against central finite differences of the CPU forward, for the loss
// L = sum(r * conv(x, W, b)) whose output gradient is r.
TEST(Conv2dBackwardReference, MatchesFiniteDifferences) {
    for (const ConvCase& t : {ConvCase{"plain", 2, conv(3, 7, 6, 4, 3, 2, 1, 1, 0, 0, 0, 0)},
                              ConvCase{"strided_padded", 2, conv(2, 7, 8, 3, 3, 3, 2, 3, 1, 2, 2, 1)}}) {
        const Conv2dConfig& c = t.config;
        const std::vector<double> x =
            testing::toDouble(testing::randomUniform(c.inputShape(t.batch).elements(), -1, 1, 1));
        const std::vector<double> w = testing::toDouble(
            testing::randomUniform(std::size_t(c.outChannels) * c.inChannels * c.kernelH * c.kernelW, -1, 1, 2));
        const std::vector<double> b = testing::toDouble(testing::randomUniform(c.outChannels, -1, 1, 3));
        const std::vector<double> r =
            testing::toDouble(testing::randomUniform(c.outputShape(t.batch).elements(), -1, 1, 4));
        const testing::ConvGradients g = testing::convBackward(c, t.batch, x, w, r);
        const auto dx = testing::numericGradient(
            [&](std::span<const double> p) { return testing::dot(r, testing::convForward(c, t.batch, p, w, b)); }, x);
        const auto dw = testing::numericGradient(
            [&](std::span<const double> p) { return testing::dot(r, testing::convForward(c, t.batch, x, p, b)); }, w);
        const auto db = testing::numericGradient(
            [&](std::span<const double> p) { return testing::dot(r, testing::convForward(c, t.batch, x, w, p)); }, b);
        EXPECT_LE(testing::gradientError(g.dx.value, dx), 1e-3) << t.name;
        EXPECT_LE(testing::gradientError(g.dw.value, dw), 1e-3) << t.name;
        EXPECT_LE(testing::gradientError(g.db.value, db), 1e-3) << t.name;
    }
}

class Conv2dBackwardTest : public testing::DeviceTest, public ::testing::WithParamInterface<ConvCase> {};

// The op serves two weight sets: set 1's forward and input gradient must use set 1's weights, packed from
// tensors in other buffers than set 0's.
TEST_P(Conv2dBackwardTest, GradientsAndBatchedForwardMatchReference) {
    const ConvCase& t = GetParam();
    Conv2dConfig c = t.config;
    c.weightSets = 2;
    const Shape inShape = c.inputShape(t.batch), outShape = c.outputShape(t.batch);
    const Shape wShape{c.outChannels, c.inChannels, c.kernelH, c.kernelW};
    const std::vector<float> x = testing::randomUniform(inShape.elements(), -1, 1, 31);
    const std::vector<float> w0 = testing::randomUniform(wShape.elements(), -0.5f, 0.5f, 35);
    const std::vector<float> w = testing::randomUniform(wShape.elements(), -0.5f, 0.5f, 32);
    const std::vector<float> b0 = testing::randomUniform(c.outChannels, -1, 1, 36);
    const std::vector<float> b = testing::randomUniform(c.outChannels, -1, 1, 33);
    const std::vector<float> dy = testing::randomUniform(outShape.elements(), -1, 1, 34);

    auto op = Conv2dBackward::create(device(), c, t.name);
    ASSERT_TRUE(op) << op.error().message;
    auto tx = testing::makeTensor(device(), inShape, x);
    auto tw0 = testing::makeTensor(device(), wShape, w0);
    auto tw = testing::makeTensor(device(), wShape, w);
    auto tb0 = testing::makeTensor(device(), {1, c.outChannels, 1, 1}, b0);
    auto tb = testing::makeTensor(device(), {1, c.outChannels, 1, 1}, b);
    auto tdy = testing::makeTensor(device(), outShape, dy);
    auto tdx = testing::makePoisoned(device(), inShape);
    auto tdw = testing::makePoisoned(device(), wShape);
    auto tdb = testing::makePoisoned(device(), {1, c.outChannels, 1, 1});
    auto ty = testing::makePoisoned(device(), outShape);
    auto ty0 = testing::makePoisoned(device(), outShape);
    ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) {
        const ops::ConvWeights sets[] = {{tw0.view(), tb0.view()}, {tw.view(), tb.view()}};
        op->recordPack(r, sets);
        r.computeBarrier();
        op->recordWeightGrad(r, tx.view(), tdy.view(), 1, tdw.view(), tdb.view());
        op->recordInputGrad(r, tdy.view(), 1, tdx.view());
        op->recordForward(r, tx.view(), 1, ty.view());
        op->recordForward(r, tx.view(), 0, ty0.view());
    }));

    const std::vector<double> xd = testing::toDouble(x), wd = testing::toDouble(w), bd = testing::toDouble(b);
    const testing::ConvGradients g = testing::convBackward(c, t.batch, xd, wd, testing::toDouble(dy));
    EXPECT_MATCHES_REFERENCE(testing::download(tdw), g.dw, 1e-5);
    EXPECT_MATCHES_REFERENCE(testing::download(tdb), g.db, 1e-5);
    EXPECT_MATCHES_REFERENCE(testing::download(tdx), g.dx, 1e-5);

    // The forward's magnitudes: sum |w x| + |b| per output, from the same taps.
    auto forward = [&](const std::vector<double>& weights, const std::vector<double>& bias) {
        testing::Reference fwd;
        fwd.value = testing::convForward(c, t.batch, xd, weights, bias);
        fwd.magnitude.assign(fwd.value.size(), 0.0);
        const std::size_t plane = std::size_t(c.outHeight()) * c.outWidth();
        for (std::size_t o = 0; o < fwd.value.size(); ++o) {
            fwd.magnitude[o] = std::abs(bias[(o / plane) % c.outChannels]);
        }
        testing::ConvTaps{c}.each(t.batch, [&](std::size_t o, std::size_t i, std::size_t k) {
            fwd.magnitude[o] += std::abs(weights[k] * xd[i]);
        });
        if (c.relu) {
            for (double& v : fwd.value) {
                v = std::max(v, 0.0);
            }
        }
        return fwd;
    };
    EXPECT_MATCHES_REFERENCE(testing::download(ty), forward(wd, bd), 1e-5);
    EXPECT_MATCHES_REFERENCE(testing::download(ty0), forward(testing::toDouble(w0), testing::toDouble(b0)), 1e-5);
}

ConvCase withRelu(ConvCase t) {
    t.config.relu = true;
    return t;
}

INSTANTIATE_TEST_SUITE_P(
    Shapes, Conv2dBackwardTest,
    ::testing::Values(ConvCase{"paper_kernel", 3, conv(3, 17, 19, 5, 6, 6, 1, 1, 0, 0, 0, 0)},
                      withRelu(ConvCase{"strided_padded_relu", 2, conv(4, 13, 11, 7, 3, 5, 2, 3, 1, 2, 2, 1)}),
                      ConvCase{"one_by_one", 5, conv(9, 5, 7, 3, 1, 1, 1, 1, 0, 0, 0, 0)},
                      ConvCase{"wide_channels", 2, conv(33, 9, 8, 37, 3, 3, 1, 1, 1, 1, 1, 1)},
                      // Unit stride, uneven padding: the direct input gradient's padding
                      // differs on every side.
                      withRelu(ConvCase{"padded_uneven", 3, conv(5, 10, 13, 6, 4, 3, 1, 1, 2, 1, 0, 2)})),
    [](const auto& p) { return std::string(p.param.name); });

class Conv2dBackwardConfigTest : public testing::DeviceTest {};

TEST_F(Conv2dBackwardConfigTest, RejectsAFusedPool) {
    Conv2dConfig c = conv(1, 8, 8, 2, 3, 3, 1, 1, 0, 0, 0, 0);
    c.poolH = c.poolW = 2;
    auto op = Conv2dBackward::create(device(), c, "pooled");
    ASSERT_FALSE(op);
    EXPECT_NE(op.error().message.find("pool"), std::string::npos) << op.error().message;
}

} // namespace
} // namespace vkface
