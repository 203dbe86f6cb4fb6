#include "engine/ops/fully_connected_backward.hpp"
#include "engine/ops/fully_connected_batched.hpp"
#include "tests/ops/training_reference.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/ops_harness.hpp"

#include <cmath>

namespace vkface {
namespace {

TEST(FullyConnectedBackwardReference, MatchesFiniteDifferences) {
    const std::uint32_t in = 7, out = 5, batch = 3;
    const auto x = testing::toDouble(testing::randomUniform(batch * in, -1, 1, 1));
    const auto w = testing::toDouble(testing::randomUniform(out * in, -1, 1, 2));
    const auto b = testing::toDouble(testing::randomUniform(out, -1, 1, 3));
    const auto r = testing::toDouble(testing::randomUniform(batch * out, -1, 1, 4));
    const testing::FcGradients g = testing::fcBackward(in, out, batch, x, w, r);
    auto loss = [&](std::span<const double> xs, std::span<const double> ws, std::span<const double> bs) {
        return testing::dot(r, testing::fcForward(in, out, batch, xs, ws, bs));
    };
    EXPECT_LE(testing::gradientError(
                  g.dx.value, testing::numericGradient([&](std::span<const double> p) { return loss(p, w, b); }, x)),
              1e-3);
    EXPECT_LE(testing::gradientError(
                  g.dw.value, testing::numericGradient([&](std::span<const double> p) { return loss(x, p, b); }, w)),
              1e-3);
    EXPECT_LE(testing::gradientError(
                  g.db.value, testing::numericGradient([&](std::span<const double> p) { return loss(x, w, p); }, b)),
              1e-3);
}

struct FcCase {
    const char* name;
    std::uint32_t in, out, batch;
    std::uint32_t chunkRows; // rows of W per binding (0: the device's own limit)
};

class FullyConnectedBackwardTest : public testing::DeviceTest, public ::testing::WithParamInterface<FcCase> {};

TEST_P(FullyConnectedBackwardTest, ForwardAndGradientsMatchReference) {
    const FcCase& t = GetParam();
    // A binding's bytes include the slack of aligning its start (ops::rowsPerBinding).
    const std::uint64_t chunkBytes =
        t.chunkRows == 0 ? 0
                         : std::uint64_t(t.chunkRows) * t.in * 4 + device().limits().minStorageBufferOffsetAlignment;
    const std::vector<float> x = testing::randomUniform(std::size_t(t.batch) * t.in, -1, 1, 41);
    const std::vector<float> w = testing::randomUniform(std::size_t(t.out) * t.in, -0.3f, 0.3f, 42);
    const std::vector<float> b = testing::randomUniform(t.out, -1, 1, 43);
    const std::vector<float> dy = testing::randomUniform(std::size_t(t.batch) * t.out, -1, 1, 44);

    auto forward = ops::FullyConnectedBatched::create(
        device(), {.inFeatures = t.in, .outFeatures = t.out, .relu = true, .maxChunkBytes = chunkBytes}, t.name);
    ASSERT_TRUE(forward) << forward.error().message;
    auto backward = ops::FullyConnectedBackward::create(
        device(), {.inFeatures = t.in, .outFeatures = t.out, .maxChunkBytes = chunkBytes}, t.name);
    ASSERT_TRUE(backward) << backward.error().message;
    if (t.chunkRows != 0) {
        EXPECT_EQ(backward->rowsPerChunk(), t.chunkRows);
    }

    auto tx = testing::makeTensor(device(), {t.batch, t.in, 1, 1}, x);
    auto tw = testing::makeTensor(device(), {t.out, t.in, 1, 1}, w);
    auto tb = testing::makeTensor(device(), {1, t.out, 1, 1}, b);
    auto tdy = testing::makeTensor(device(), {t.batch, t.out, 1, 1}, dy);
    auto ty = testing::makePoisoned(device(), {t.batch, t.out, 1, 1});
    auto tdw = testing::makePoisoned(device(), {t.out, t.in, 1, 1});
    auto tdb = testing::makePoisoned(device(), {1, t.out, 1, 1});
    // dx is the middle slice of a wider gradient, as a concatenation's input gradient is; in whole vec4s where
    // the layer's width is (the direct kernel's shapes).
    const std::uint32_t wide = t.in + (t.in % 4 == 0 ? 12 : 9);
    auto tdx = testing::makePoisoned(device(), {t.batch, wide, 1, 1});
    ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) {
        forward->record(r, tx.view(), tw.view(), tb.view(), ty.view());
        backward->record(r, tx.view(), tdy.view(), tw.view(), tdw.view(), tdb.view(), tdx.view().features(4, t.in));
    }));

    const auto xd = testing::toDouble(x), wd = testing::toDouble(w), bd = testing::toDouble(b);
    testing::Reference fwd;
    fwd.value = testing::fcForward(t.in, t.out, t.batch, xd, wd, bd);
    for (std::uint32_t n = 0; n < t.batch; ++n) {
        for (std::uint32_t o = 0; o < t.out; ++o) {
            double mag = std::abs(bd[o]);
            for (std::uint32_t i = 0; i < t.in; ++i) {
                mag += std::abs(wd[std::size_t(o) * t.in + i] * xd[std::size_t(n) * t.in + i]);
            }
            fwd.magnitude.push_back(mag);
            double& v = fwd.value[std::size_t(n) * t.out + o];
            v = std::max(v, 0.0);
        }
    }
    EXPECT_MATCHES_REFERENCE(testing::download(ty), fwd, 1e-5);

    const testing::FcGradients g = testing::fcBackward(t.in, t.out, t.batch, xd, wd, testing::toDouble(dy));
    EXPECT_MATCHES_REFERENCE(testing::download(tdw), g.dw, 1e-5);
    EXPECT_MATCHES_REFERENCE(testing::download(tdb), g.db, 1e-5);
    const std::vector<float> dxWide = testing::download(tdx);
    std::vector<float> dx;
    for (std::uint32_t n = 0; n < t.batch; ++n) {
        for (std::uint32_t i = 0; i < wide; ++i) {
            const float v = dxWide[std::size_t(n) * wide + i];
            if (i >= 4 && i < 4 + t.in) {
                dx.push_back(v);
            } else {
                EXPECT_TRUE(std::isnan(v)) << "written outside the slice at " << n << ", " << i;
            }
        }
    }
    EXPECT_MATCHES_REFERENCE(dx, g.dx, 1e-5);
}

INSTANTIATE_TEST_SUITE_P(Shapes, FullyConnectedBackwardTest,
                         ::testing::Values(FcCase{"small", 37, 23, 5, 0}, FcCase{"batch64_chunked", 300, 70, 64, 20},
                                           FcCase{"one_feature", 1, 3, 2, 0}, FcCase{"one_row_chunks", 45, 3, 7, 1},
                                           // Whole vec4s (fully_connected_backward.comp): rows and columns that
                                           // are not whole blocks, chunks added to dx.
                                           FcCase{"vec4s", 52, 20, 12, 0}, FcCase{"vec4s_chunked", 68, 28, 8, 12},
                                           FcCase{"vec4s_batch64", 304, 36, 64, 0}),
                         [](const auto& p) { return std::string(p.param.name); });

} // namespace
} // namespace vkface
