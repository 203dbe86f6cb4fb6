#include "engine/ops/activation.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/ops_harness.hpp"
#include "tests/support/reference.hpp"

#include <cmath>

namespace vkface {
namespace {

using ops::Activation;
using ops::ActivationKind;

testing::Reference activationReference(ActivationKind kind, std::span<const float> x) {
    testing::Reference ref;
    for (float v : x) {
        const double d = v;
        const double y = kind == ActivationKind::Relu ? std::max(d, 0.0) : 1.0 / (1.0 + std::exp(-d));
        ref.value.push_back(y);
        ref.magnitude.push_back(std::abs(y));
    }
    return ref;
}

class ActivationTest : public testing::DeviceTest, public ::testing::WithParamInterface<ActivationKind> {};

TEST_P(ActivationTest, MatchesReferenceOnOddShape) {
    const ActivationKind kind = GetParam();
    const Shape shape{3, 5, 13, 17};
    const std::vector<float> x = testing::randomUniform(shape.elements(), -9.0f, 9.0f, 11);
    auto op = Activation::create(device(), kind, static_cast<std::uint32_t>(shape.perItem()), "act");
    ASSERT_TRUE(op) << op.error().message;

    auto in = testing::makeTensor(device(), shape, x);
    auto out = testing::makePoisoned(device(), shape);
    ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) { op->record(r, in.view(), out.view()); }));
    const std::vector<float> y = testing::download(out);
    EXPECT_MATCHES_REFERENCE(y, activationReference(kind, x), 1e-5);
}

TEST_P(ActivationTest, InPlaceOnASliceLeavesTheRestAlone) {
    // A 7-feature slice of a 19-feature tensor, the way a concatenation's input is laid out.
    const ActivationKind kind = GetParam();
    const Shape whole{4, 19, 1, 1};
    std::vector<float> x = testing::randomUniform(whole.elements(), -5.0f, 5.0f, 12);
    auto op = Activation::create(device(), kind, 7, "act slice");
    ASSERT_TRUE(op) << op.error().message;
    auto t = testing::makeTensor(device(), whole, x);
    const TensorView slice = t.view().features(6, 7);
    ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) { op->record(r, slice, slice); }));
    const std::vector<float> y = testing::download(t);

    std::vector<float> inside;
    testing::Reference ref;
    for (std::uint32_t n = 0; n < whole.n; ++n) {
        for (std::uint32_t i = 0; i < 19; ++i) {
            const float v = x[n * 19 + i];
            if (i >= 6 && i < 13) {
                inside.push_back(v);
            } else {
                EXPECT_EQ(y[n * 19 + i], v) << "element outside the slice changed";
            }
        }
    }
    std::vector<float> got;
    for (std::uint32_t n = 0; n < whole.n; ++n) {
        for (std::uint32_t i = 6; i < 13; ++i) {
            got.push_back(y[n * 19 + i]);
        }
    }
    EXPECT_MATCHES_REFERENCE(got, activationReference(kind, inside), 1e-5);
}

TEST_P(ActivationTest, NaNInputStaysNaN) {
    const ActivationKind kind = GetParam();
    const Shape shape{1, 3, 1, 1};
    const std::vector<float> x = {std::nanf(""), -1.0f, 2.0f};
    auto op = Activation::create(device(), kind, 3, "act nan");
    ASSERT_TRUE(op) << op.error().message;
    auto in = testing::makeTensor(device(), shape, x);
    auto out = testing::makePoisoned(device(), shape);
    ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) { op->record(r, in.view(), out.view()); }));
    const std::vector<float> y = testing::download(out);
    EXPECT_TRUE(std::isnan(y[0]));
    EXPECT_FALSE(std::isnan(y[1]));
    EXPECT_FALSE(std::isnan(y[2]));
}

INSTANTIATE_TEST_SUITE_P(Kinds, ActivationTest, ::testing::Values(ActivationKind::Relu, ActivationKind::Sigmoid),
                         [](const auto& p) { return std::string(ops::activationName(p.param)); });

} // namespace
} // namespace vkface
