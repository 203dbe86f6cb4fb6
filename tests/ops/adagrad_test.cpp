#include "engine/ops/adagrad.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/ops_harness.hpp"
#include "tests/support/reference.hpp"

#include <cmath>

namespace vkface {
namespace {

class AdagradTest : public testing::DeviceTest {};

// Three steps with different learning rates (a schedule) and different gradients, against the update in
// double precision; the weights are a slice of a larger buffer, which the update must leave alone outside.
// In both forms: the three tensors read through texel views, and through storage buffers only.
class AdagradFormTest : public testing::DeviceTest, public ::testing::WithParamInterface<bool> {};

TEST_P(AdagradFormTest, StepsMatchReference) {
    const std::uint32_t count = 1001, pad = 7;
    const std::vector<float> w0 = testing::randomUniform(count + 2 * pad, -1, 1, 81);
    auto op = ops::Adagrad::create(device(), 1e-6f, "adagrad", /*texelInput=*/GetParam());
    ASSERT_TRUE(op) << op.error().message;
    auto tw = testing::makeTensor(device(), {1, count + 2 * pad, 1, 1}, w0);
    auto th = testing::makeTensor(device(), {1, count, 1, 1}, std::vector<float>(count, 0.0f));
    std::vector<double> w(w0.begin() + pad, w0.begin() + pad + count), h(count, 0.0);
    const float rates[] = {0.01f, 0.003f, 0.0001f};
    std::vector<double> magnitude(count, 0.0);
    for (std::uint32_t step = 0; step < 3; ++step) {
        std::vector<float> g = testing::randomUniform(count, -2, 2, 90 + step);
        g[5] = 0.0f; // a zero gradient leaves its weight where it is
        auto tg = testing::makeTensor(device(), {1, count, 1, 1}, g);
        ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) {
            op->record(r, tw.view().features(pad, count), tg.view(), th.view(), rates[step]);
        }));
        for (std::uint32_t i = 0; i < count; ++i) {
            h[i] += double(g[i]) * g[i];
            const double delta = rates[step] * g[i] / (std::sqrt(h[i]) + 1e-6);
            w[i] -= delta;
            magnitude[i] += std::abs(delta);
        }
    }
    const std::vector<float> got = testing::download(tw);
    testing::Reference ref{w, {}};
    for (std::uint32_t i = 0; i < count; ++i) {
        ref.magnitude.push_back(std::abs(w[i]) + magnitude[i]);
    }
    EXPECT_MATCHES_REFERENCE(std::span(got).subspan(pad, count), ref, 1e-6);
    EXPECT_EQ(got[pad + 5], w0[pad + 5]);
    for (std::uint32_t i = 0; i < pad; ++i) {
        EXPECT_EQ(got[i], w0[i]);
        EXPECT_EQ(got[pad + count + i], w0[pad + count + i]);
    }
    testing::Reference href{h, h};
    EXPECT_MATCHES_REFERENCE(testing::download(th), href, 1e-6);
}

INSTANTIATE_TEST_SUITE_P(Forms, AdagradFormTest, ::testing::Bool(),
                         [](const auto& p) { return std::string(p.param ? "texels" : "storage"); });

TEST_F(AdagradTest, RejectsANonPositiveEpsilon) {
    auto op = ops::Adagrad::create(device(), 0.0f, "adagrad");
    ASSERT_FALSE(op);
    EXPECT_NE(op.error().message.find("epsilon"), std::string::npos) << op.error().message;
}

TEST(LearningRateSchedule, GoesGeometricallyFromFirstToLast) {
    EXPECT_DOUBLE_EQ(ops::learningRateAt(0, 101, 0.01, 0.0001), 0.01);
    EXPECT_NEAR(ops::learningRateAt(50, 101, 0.01, 0.0001), 0.001, 1e-15);
    EXPECT_NEAR(ops::learningRateAt(100, 101, 0.01, 0.0001), 0.0001, 1e-17);
    EXPECT_NEAR(ops::learningRateAt(500, 101, 0.01, 0.0001), 0.0001, 1e-17) << "past the end it stays at the last";
    for (std::uint64_t s = 1; s < 101; ++s) {
        EXPECT_LT(ops::learningRateAt(s, 101, 0.01, 0.0001), ops::learningRateAt(s - 1, 101, 0.01, 0.0001));
    }
}

} // namespace
} // namespace vkface
