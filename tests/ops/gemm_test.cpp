#include "engine/ops/gemm.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/ops_harness.hpp"
#include "tests/support/reference.hpp"

#include <cmath>

namespace vkface {
namespace {

using ops::Gemm;
using ops::GemmBias;
using ops::GemmConfig;

struct DenseCase {
    const char* name;
    std::uint32_t m, n, k;
    bool transA, transB; // A stored K x M, B stored N x K
    GemmBias bias;
    bool relu, accumulate;
    std::uint32_t blockRows = 8;
};

class GemmTest : public testing::DeviceTest, public ::testing::WithParamInterface<DenseCase> {};

TEST_P(GemmTest, DenseProductMatchesReference) {
    const DenseCase& t = GetParam();
    const std::vector<float> a = testing::randomUniform(std::size_t(t.m) * t.k, -1.0f, 1.0f, 21);
    const std::vector<float> b = testing::randomUniform(std::size_t(t.k) * t.n, -1.0f, 1.0f, 22);
    const std::uint32_t biasCount = t.bias == GemmBias::PerRow ? t.m : t.n;
    const std::vector<float> bias = testing::randomUniform(biasCount, -2.0f, 2.0f, 23);
    // C is a slice of a wider matrix: rows of n + 5 floats, starting 3 floats in.
    const std::uint32_t cStride = t.n + 5;
    const Shape cShape{t.m, cStride, 1, 1};
    const std::vector<float> c0 = testing::randomUniform(cShape.elements(), -1.0f, 1.0f, 24);

    auto op = Gemm::create(
        device(), GemmConfig{.bias = t.bias, .relu = t.relu, .accumulate = t.accumulate, .blockRows = t.blockRows},
        t.name);
    ASSERT_TRUE(op) << op.error().message;
    auto ta = testing::makeTensor(device(), {1, t.m * t.k, 1, 1}, a);
    auto tb = testing::makeTensor(device(), {1, t.k * t.n, 1, 1}, b);
    auto tbias = testing::makeTensor(device(), {1, biasCount, 1, 1}, bias);
    Tensor tc = t.accumulate ? testing::makeTensor(device(), cShape, c0) : testing::makePoisoned(device(), cShape);
    const ops::GemmOperand opA{.span = ta.view(), .rowStride = t.transA ? 1 : t.k, .colStride = t.transA ? t.m : 1};
    const ops::GemmOperand opB{.span = tb.view(), .rowStride = t.transB ? 1 : t.n, .colStride = t.transB ? t.k : 1};
    const ops::GemmOperand opC{.span = tc.view().features(3, t.n), .rowStride = cStride};
    const std::optional<TensorView> biasView =
        t.bias == GemmBias::None ? std::nullopt : std::optional<TensorView>(tbias.view());
    ASSERT_TRUE(testing::runRecorded(
        device(), [&](Recorder& r) { op->record(r, {.m = t.m, .n = t.n, .k = t.k}, opA, opB, biasView, opC); }));
    const std::vector<float> got = testing::download(tc);

    std::vector<float> inside;
    testing::Reference ref;
    for (std::uint32_t i = 0; i < t.m; ++i) {
        for (std::uint32_t col = 0; col < cStride; ++col) {
            const float g = got[std::size_t(i) * cStride + col];
            if (col < 3 || col >= 3 + t.n) {
                if (t.accumulate) {
                    EXPECT_EQ(g, c0[std::size_t(i) * cStride + col]) << "outside the slice";
                } else {
                    EXPECT_TRUE(std::isnan(g)) << "outside the slice";
                }
                continue;
            }
            const std::uint32_t j = col - 3;
            double v = 0, mag = 0;
            for (std::uint32_t k = 0; k < t.k; ++k) {
                const double x = a[t.transA ? std::size_t(k) * t.m + i : std::size_t(i) * t.k + k];
                const double y = b[t.transB ? std::size_t(j) * t.k + k : std::size_t(k) * t.n + j];
                v += x * y;
                mag += std::abs(x * y);
            }
            if (t.accumulate) {
                v += c0[std::size_t(i) * cStride + col];
                mag += std::abs(c0[std::size_t(i) * cStride + col]);
            }
            if (t.bias != GemmBias::None) {
                const double bv = bias[t.bias == GemmBias::PerRow ? i : j];
                v += bv;
                mag += std::abs(bv);
            }
            if (t.relu) {
                v = std::max(v, 0.0);
            }
            inside.push_back(g);
            ref.value.push_back(v);
            ref.magnitude.push_back(mag);
        }
    }
    EXPECT_MATCHES_REFERENCE(inside, ref, 1e-5);
}

INSTANTIATE_TEST_SUITE_P(
    Shapes, GemmTest,
    ::testing::Values(DenseCase{"plain", 37, 45, 67, false, false, GemmBias::None, false, false},
                      DenseCase{"bias_relu", 33, 70, 517, false, true, GemmBias::PerColumn, true, false},
                      DenseCase{"transposed_a", 65, 31, 129, true, false, GemmBias::PerRow, false, false},
                      DenseCase{"both_transposed", 7, 100, 19, true, true, GemmBias::None, false, false},
                      DenseCase{"accumulate", 41, 29, 53, false, false, GemmBias::None, false, true},
                      DenseCase{"short_tile", 37, 45, 67, false, true, GemmBias::PerRow, true, false, 4},
                      DenseCase{"short_tile_tall", 101, 70, 33, true, false, GemmBias::None, false, true, 4},
                      DenseCase{"one_by_one", 1, 1, 1, false, false, GemmBias::PerColumn, false, false}),
    [](const auto& p) { return std::string(p.param.name); });

class GemmConfigTest : public testing::DeviceTest {};

TEST_F(GemmConfigTest, RejectsATileItHasNot) {
    auto op = Gemm::create(device(), GemmConfig{.blockRows = 5}, "bad tile");
    ASSERT_FALSE(op);
    EXPECT_NE(op.error().message.find("rows per invocation"), std::string::npos) << op.error().message;
}

TEST_F(GemmConfigTest, RejectsALayoutThatOperandCannotTake) {
    auto op = Gemm::create(device(), GemmConfig{.a = ops::GemmLayout::Patches}, "bad");
    ASSERT_FALSE(op);
    EXPECT_NE(op.error().message.find("layout"), std::string::npos) << op.error().message;
}

} // namespace
} // namespace vkface
