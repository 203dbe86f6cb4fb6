#include "engine/ops/activation.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/ops_harness.hpp"
#include "tests/support/reference.hpp"

#include <algorithm>
#include <cmath>

namespace vkface {
namespace {

using ops::Activation;
using ops::ActivationKind;

testing::Reference activationReference(ActivationKind kind, std::span<const float> x) {
    testing::Reference ref;
    for (float v : x) {
        const double d = v;
        const double y = kind == ActivationKind::Relu      ? std::max(d, 0.0)
                         : kind == ActivationKind::Sigmoid ? 1.0 / (1.0 + std::exp(-d))
                                                           : std::clamp(d, 0.0, 1.0);
        ref.value.push_back(y);
        ref.magnitude.push_back(std::abs(y));
    }
    return ref;
}

struct ActivationConfig {
    ActivationKind kind = ActivationKind::Relu;
    Shape shape{3, 5, 13, 17};
};

testing::OpOutcome runActivation(DeviceContext& device, const ActivationConfig& c, const std::string& name) {
    const std::vector<float> x = testing::randomUniform(c.shape.elements(), -9.0f, 9.0f, 11);
    auto op = Activation::create(device, c.kind, static_cast<std::uint32_t>(c.shape.perItem()), name);
    if (!op) {
        return testing::failedSetup(op.error().message);
    }
    const testing::OpInput inputs[] = {{c.shape, x}};
    const Shape outputs[] = {c.shape};
    auto got = testing::runOp(device, inputs, outputs, [&](Recorder& r, auto i, auto o) { op->record(r, i[0], o[0]); });
    return {std::move(got[0]), activationReference(c.kind, x), 1e-5};
}

using ActivationTest = testing::OpTest<ActivationConfig>;

TEST_P(ActivationTest, MatchesReferenceOnOddShape) {
    expectMatches(runActivation(device(), config(), caseName()));
}

VKFACE_OP_CASES(ActivationTest,
                (std::vector<testing::OpCase<ActivationConfig>>{{"relu", {.kind = ActivationKind::Relu}},
                                                                {"sigmoid", {.kind = ActivationKind::Sigmoid}},
                                                                {"unit_range", {.kind = ActivationKind::UnitRange}}}),
                Precision::Fp32);

// Properties of each kind beyond the reference: in place on a slice, NaN through.
class ActivationKinds : public testing::DeviceTest, public ::testing::WithParamInterface<ActivationKind> {};

TEST_P(ActivationKinds, InPlaceOnASliceLeavesTheRestAlone) {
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

TEST_P(ActivationKinds, NaNInputStaysNaN) {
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

INSTANTIATE_TEST_SUITE_P(Kinds, ActivationKinds,
                         ::testing::Values(ActivationKind::Relu, ActivationKind::Sigmoid, ActivationKind::UnitRange),
                         [](const auto& p) {
                             std::string name = ops::activationName(p.param);
                             std::replace(name.begin(), name.end(), '-', '_');
                             return name;
                         });

} // namespace
} // namespace vkface
