#include "engine/ops/activation_backward.hpp"
#include "tests/ops/training_reference.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/ops_harness.hpp"

namespace vkface {
namespace {

using ops::ActivationKind;

double activate(ActivationKind kind, double z) {
    return kind == ActivationKind::Relu ? std::max(z, 0.0) : testing::sigmoid(z);
}

// dx from the forward's output y, as the kernel computes it.
testing::Reference backwardReference(ActivationKind kind, std::span<const float> y, std::span<const float> dy) {
    testing::Reference ref;
    for (std::size_t i = 0; i < y.size(); ++i) {
        const double v = kind == ActivationKind::Relu ? (y[i] > 0 ? dy[i] : 0.0) : double(dy[i]) * y[i] * (1.0 - y[i]);
        ref.value.push_back(v);
        ref.magnitude.push_back(std::abs(v));
    }
    return ref;
}

class ActivationBackwardTest : public testing::DeviceTest, public ::testing::WithParamInterface<ActivationKind> {};

// Through the forward's output: dx = dy f'(z) with f' written in terms of y = f(z), against central
// differences of f at z.
TEST_P(ActivationBackwardTest, ReferenceMatchesFiniteDifferences) {
    const ActivationKind kind = GetParam();
    const auto z = testing::toDouble(testing::randomUniform(101, -6, 6, 7));
    const auto r = testing::toDouble(testing::randomUniform(101, -1, 1, 8));
    std::vector<float> y, dy;
    for (std::size_t i = 0; i < z.size(); ++i) {
        y.push_back(static_cast<float>(activate(kind, z[i])));
        dy.push_back(static_cast<float>(r[i]));
    }
    const testing::Reference analytic = backwardReference(kind, y, dy);
    const auto numeric = testing::numericGradient(
        [&](std::span<const double> p) {
            double s = 0;
            for (std::size_t i = 0; i < p.size(); ++i) {
                s += double(dy[i]) * activate(kind, p[i]);
            }
            return s;
        },
        z);
    // y is rounded to fp32, so the sigmoid's y (1 - y) carries fp32's error, well under 1e-3.
    EXPECT_LE(testing::gradientError(analytic.value, numeric), 1e-3);
}

TEST_P(ActivationBackwardTest, MatchesReferenceOnOddShape) {
    const ActivationKind kind = GetParam();
    const Shape shape{3, 5, 13, 17};
    std::vector<float> y = testing::randomUniform(shape.elements(), -2, 2, 61);
    for (float& v : y) {
        v = static_cast<float>(activate(kind, v));
    }
    const std::vector<float> dy = testing::randomUniform(shape.elements(), -1, 1, 62);
    auto op = ops::ActivationBackward::create(device(), kind, static_cast<std::uint32_t>(shape.perItem()), "act");
    ASSERT_TRUE(op) << op.error().message;
    auto ty = testing::makeTensor(device(), shape, y);
    auto tdy = testing::makeTensor(device(), shape, dy);
    auto tdx = testing::makePoisoned(device(), shape);
    ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) { op->record(r, ty.view(), tdy.view(), tdx.view()); }));
    EXPECT_MATCHES_REFERENCE(testing::download(tdx), backwardReference(kind, y, dy), 1e-6);
}

TEST_P(ActivationBackwardTest, InPlaceOnTheGradient) {
    const ActivationKind kind = GetParam();
    const Shape shape{2, 29, 1, 1};
    std::vector<float> y = testing::randomUniform(shape.elements(), -2, 2, 63);
    for (float& v : y) {
        v = static_cast<float>(activate(kind, v));
    }
    const std::vector<float> dy = testing::randomUniform(shape.elements(), -1, 1, 64);
    auto op = ops::ActivationBackward::create(device(), kind, 29, "act in place");
    ASSERT_TRUE(op) << op.error().message;
    auto ty = testing::makeTensor(device(), shape, y);
    auto tg = testing::makeTensor(device(), shape, dy);
    ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) { op->record(r, ty.view(), tg.view(), tg.view()); }));
    EXPECT_MATCHES_REFERENCE(testing::download(tg), backwardReference(kind, y, dy), 1e-6);
}

INSTANTIATE_TEST_SUITE_P(Kinds, ActivationBackwardTest,
                         ::testing::Values(ActivationKind::Relu, ActivationKind::Sigmoid),
                         [](const auto& p) { return std::string(ops::activationName(p.param)); });

} // namespace
} // namespace vkface
