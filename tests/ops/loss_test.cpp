#include "engine/ops/loss.hpp"
#include "tests/ops/training_reference.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/ops_harness.hpp"

#include <cmath>

namespace vkface {
namespace {

using ops::LossKind;

class LossTest : public testing::DeviceTest, public ::testing::WithParamInterface<LossKind> {};

TEST_P(LossTest, ReferenceGradientMatchesFiniteDifferences) {
    const bool logistic = GetParam() == LossKind::Logistic;
    const auto p = testing::toDouble(testing::randomUniform(3 * 11, -4, 4, 9));
    auto t = testing::toDouble(testing::randomUniform(3 * 11, 0, 1, 10));
    const auto numeric =
        testing::numericGradient([&](std::span<const double> q) { return testing::lossValue(logistic, q, t); }, p);
    EXPECT_LE(testing::gradientError(testing::lossGradient(logistic, p, t), numeric), 1e-3);
}

TEST_P(LossTest, ValueAndGradientMatchReference) {
    const LossKind kind = GetParam();
    const bool logistic = kind == LossKind::Logistic;
    const std::uint32_t batch = 64, features = 37;
    // Logits out to +-40, where a naive log(1 + exp(z)) overflows in fp32.
    std::vector<float> p =
        testing::randomUniform(batch * features, logistic ? -40.0f : -2.0f, logistic ? 40.0f : 2.0f, 71);
    std::vector<float> t = testing::randomUniform(batch * features, 0, 1, 72);
    auto op = ops::Loss::create(device(), kind, features, "loss");
    ASSERT_TRUE(op) << op.error().message;
    // The prediction is a slice of a wider output, as a network's head may be.
    const std::uint32_t wide = features + 3;
    std::vector<float> pWide(batch * wide, 100.0f);
    for (std::uint32_t n = 0; n < batch; ++n) {
        for (std::uint32_t f = 0; f < features; ++f) {
            pWide[n * wide + 2 + f] = p[n * features + f];
        }
    }
    auto tp = testing::makeTensor(device(), {batch, wide, 1, 1}, pWide);
    auto tt = testing::makeTensor(device(), {batch, features, 1, 1}, t);
    auto tg = testing::makePoisoned(device(), {batch, features, 1, 1});
    auto tv = testing::makePoisoned(device(), {1, 1, 1, 1});
    ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) {
        op->record(r, tp.view().features(2, features), tt.view(), tg.view(), tv.view());
    }));
    const auto pd = testing::toDouble(p), td = testing::toDouble(t);
    const std::vector<double> g = testing::lossGradient(logistic, pd, td);
    testing::Reference gref{g, {}};
    for (double v : g) {
        // The gradient's terms: p and t each divided by the count (for the logistic, sigmoid(p) and t).
        gref.magnitude.push_back(std::max(std::abs(v), 2.0 / double(p.size())));
    }
    EXPECT_MATCHES_REFERENCE(testing::download(tg), gref, 1e-5);
    const double value = testing::lossValue(logistic, pd, td);
    const float got = testing::download(tv)[0];
    EXPECT_NEAR(got, value, 1e-5 * std::abs(value)) << "loss value";
}

class L2LossTest : public testing::DeviceTest {};

TEST_F(L2LossTest, PerfectPredictionIsZero) {
    const std::vector<float> p = testing::randomUniform(5 * 3, -1, 1, 73);
    auto op = ops::Loss::create(device(), LossKind::L2, 3, "loss zero");
    ASSERT_TRUE(op) << op.error().message;
    auto tp = testing::makeTensor(device(), {5, 3, 1, 1}, p);
    auto tt = testing::makeTensor(device(), {5, 3, 1, 1}, p);
    auto tg = testing::makePoisoned(device(), {5, 3, 1, 1});
    auto tv = testing::makePoisoned(device(), {1, 1, 1, 1});
    ASSERT_TRUE(testing::runRecorded(device(),
                                     [&](Recorder& r) { op->record(r, tp.view(), tt.view(), tg.view(), tv.view()); }));
    EXPECT_EQ(testing::download(tv)[0], 0.0f);
    for (float v : testing::download(tg)) {
        EXPECT_EQ(v, 0.0f);
    }
}

INSTANTIATE_TEST_SUITE_P(Kinds, LossTest, ::testing::Values(LossKind::L2, LossKind::Logistic),
                         [](const auto& p) { return std::string(ops::lossName(p.param)); });

} // namespace
} // namespace vkface
