#include "engine/ops/fully_connected_batched.hpp"
#include "tests/ops/training_reference.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/ops_harness.hpp"

#include <cmath>

namespace vkface {
namespace {

struct FcBatchedCase {
    const char* name;
    std::uint32_t in, out, batch;
    bool relu;
    std::uint32_t chunkRows;   // rows of W per binding (0: the device's own limit)
    std::uint32_t minSlices;   // the direct kernel's slices at least (0: the matrix product's shapes)
    std::uint32_t inputOffset; // x is a slice of a wider tensor from this feature on (a multiple of 4: direct)
};

class FullyConnectedBatchedTest : public testing::DeviceTest, public ::testing::WithParamInterface<FcBatchedCase> {};

// The forward against the double-precision reference, x and y slices of wider tensors (y's neighbours poisoned
// and left so), in each of the kernel's forms: one slice, several slices added by the second dispatch, chunks of
// W's rows, and shapes that are not whole vec4s (the matrix product).
TEST_P(FullyConnectedBatchedTest, MatchesReference) {
    const FcBatchedCase& t = GetParam();
    const std::uint64_t chunkBytes =
        t.chunkRows == 0 ? 0
                         : std::uint64_t(t.chunkRows) * t.in * 4 + device().limits().minStorageBufferOffsetAlignment;
    auto op = ops::FullyConnectedBatched::create(
        device(), {.inFeatures = t.in, .outFeatures = t.out, .relu = t.relu, .maxChunkBytes = chunkBytes}, t.name);
    ASSERT_TRUE(op) << op.error().message;
    if (t.chunkRows != 0) {
        EXPECT_EQ(op->rowsPerChunk(), t.chunkRows);
    }
    EXPECT_GE(op->slicesFor(t.batch), std::max(t.minSlices, 1u));

    const std::uint32_t xWide = t.in + t.inputOffset + 8, yWide = t.out + 7;
    const std::vector<float> x = testing::randomUniform(std::size_t(t.batch) * xWide, -1, 1, 61);
    const std::vector<float> w = testing::randomUniform(std::size_t(t.out) * t.in, -0.3f, 0.3f, 62);
    const std::vector<float> b = testing::randomUniform(t.out, -1, 1, 63);
    auto tx = testing::makeTensor(device(), {t.batch, xWide, 1, 1}, x);
    auto tw = testing::makeTensor(device(), {t.out, t.in, 1, 1}, w);
    auto tb = testing::makeTensor(device(), {1, t.out, 1, 1}, b);
    auto ty = testing::makePoisoned(device(), {t.batch, yWide, 1, 1});
    ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) {
        op->record(r, tx.view().features(t.inputOffset, t.in), tw.view(), tb.view(), ty.view().features(3, t.out));
    }));

    std::vector<double> xd;
    for (std::uint32_t n = 0; n < t.batch; ++n) {
        for (std::uint32_t i = 0; i < t.in; ++i) {
            xd.push_back(x[std::size_t(n) * xWide + t.inputOffset + i]);
        }
    }
    const auto wd = testing::toDouble(w), bd = testing::toDouble(b);
    testing::Reference ref;
    ref.value = testing::fcForward(t.in, t.out, t.batch, xd, wd, bd);
    for (std::uint32_t n = 0; n < t.batch; ++n) {
        for (std::uint32_t o = 0; o < t.out; ++o) {
            double mag = std::abs(bd[o]);
            for (std::uint32_t i = 0; i < t.in; ++i) {
                mag += std::abs(wd[std::size_t(o) * t.in + i] * xd[std::size_t(n) * t.in + i]);
            }
            ref.magnitude.push_back(mag);
            double& v = ref.value[std::size_t(n) * t.out + o];
            v = t.relu ? std::max(v, 0.0) : v;
        }
    }
    const std::vector<float> yWideGot = testing::download(ty);
    std::vector<float> got;
    for (std::uint32_t n = 0; n < t.batch; ++n) {
        for (std::uint32_t o = 0; o < yWide; ++o) {
            const float v = yWideGot[std::size_t(n) * yWide + o];
            if (o >= 3 && o < 3 + t.out) {
                got.push_back(v);
            } else {
                EXPECT_TRUE(std::isnan(v)) << "written outside y's slice at " << n << ", " << o;
            }
        }
    }
    EXPECT_MATCHES_REFERENCE(got, ref, 1e-5);
}

INSTANTIATE_TEST_SUITE_P(
    Shapes, FullyConnectedBatchedTest,
    ::testing::Values(
        // The shipped mouth network's first layer, made odd: 333 vec4s of inputs, outputs and items that are not
        // whole blocks, so that the partial sums of several slices meet in the second dispatch.
        FcBatchedCase{"fc1_like", 1332, 37, 61, true, 0, 4, 4},
        FcBatchedCase{"fc1_like_linear", 1332, 37, 61, false, 0, 4, 0},
        FcBatchedCase{"one_slice", 20, 13, 9, true, 0, 1, 8}, FcBatchedCase{"batch64_fc2", 192, 50, 64, false, 0, 1, 0},
        FcBatchedCase{"chunked_slices", 516, 29, 64, true, 12, 2, 4},
        FcBatchedCase{"small_batch", 1028, 11, 3, true, 0, 2, 0}, FcBatchedCase{"one_item", 256, 5, 1, false, 0, 1, 0},
        // Not whole vec4s: the matrix product.
        FcBatchedCase{"not_vec4s", 37, 23, 5, true, 0, 0, 0},
        FcBatchedCase{"offset_not_vec4", 64, 9, 7, true, 0, 0, 3}),
    [](const auto& p) { return std::string(p.param.name); });

TEST_F(FullyConnectedBatchedTest, SlicesKeepToThePartialSumsOfTheLargestBatch) {
    auto op =
        ops::FullyConnectedBatched::create(device(), {.inFeatures = 4096, .outFeatures = 64, .maxBatch = 64}, "slices");
    ASSERT_TRUE(op) << op.error().message;
    const std::uint32_t most = op->slicesFor(64);
    EXPECT_GT(most, 1u);
    for (std::uint32_t batch : {1u, 7u, 33u, 63u}) {
        EXPECT_LE(std::uint64_t(op->slicesFor(batch)) * batch, std::uint64_t(most) * 64) << batch;
    }
    EXPECT_EQ(op->slicesFor(65), 1u) << "past the batch the partial sums are sized for, one slice";
}

} // namespace
} // namespace vkface
