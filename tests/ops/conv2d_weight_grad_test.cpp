#include "engine/ops/conv2d_weight_grad.hpp"
#include "tests/ops/training_reference.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/ops_harness.hpp"

#include <fmt/format.h>

namespace vkface {
namespace {

using ops::Conv2dConfig;
using ops::Conv2dWeightGrad;
using ops::Conv2dWeightGradTiling;

struct WeightGradCase {
    const char* name;
    std::uint32_t batch;
    Conv2dConfig config;
    std::optional<Conv2dWeightGradTiling> tiling; // nullopt: the default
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
                        .padRight = pr,
                        .weightSets = 2};
}

Conv2dWeightGradTiling tiling(std::uint32_t channelVec4s, std::uint32_t kernelRows, std::uint32_t outputsPerRow,
                              std::uint32_t splits, bool texel, std::uint32_t itemsPerDispatch = 0) {
    return Conv2dWeightGradTiling{.channelVec4s = channelVec4s,
                                  .kernelRows = kernelRows,
                                  .outputsPerRow = outputsPerRow,
                                  .splits = splits,
                                  .workgroupSize = 8,
                                  .texelInput = texel,
                                  .itemsPerDispatch = itemsPerDispatch};
}

class Conv2dWeightGradTest : public testing::DeviceTest, public ::testing::WithParamInterface<WeightGradCase> {};

// Both sets' gradients recorded back to back without a barrier (the towers of one scale), each compared with
// the double-precision reference (whose own gradients are checked against finite differences in
// conv2d_backward_test.cpp). x and dy are items of wider buffers, at odd offsets.
TEST_P(Conv2dWeightGradTest, MatchesReference) {
    const WeightGradCase& t = GetParam();
    const Conv2dConfig& c = t.config;
    auto op = t.tiling ? Conv2dWeightGrad::create(device(), c, *t.tiling, t.name)
                       : Conv2dWeightGrad::create(device(), c, t.name);
    ASSERT_TRUE(op) << op.error().message;
    const Shape inShape = c.inputShape(t.batch), outShape = c.outputShape(t.batch);
    const Shape wShape{c.outChannels, c.inChannels, c.kernelH, c.kernelW}, bShape{1, c.outChannels, 1, 1};
    const std::uint32_t xStride = static_cast<std::uint32_t>(inShape.perItem()) + 5;
    const std::uint32_t dyStride = static_cast<std::uint32_t>(outShape.perItem()) + 3;
    std::vector<Tensor> dw, db;
    std::vector<std::vector<float>> xs, dys;
    std::vector<Tensor> xt, dyt;
    for (std::uint32_t set = 0; set < 2; ++set) {
        xs.push_back(testing::randomUniform(std::size_t(xStride) * t.batch + 7, -1, 1, 41 + set));
        dys.push_back(testing::randomUniform(std::size_t(dyStride) * t.batch + 2, -1, 1, 43 + set));
        xt.push_back(testing::makeTensor(device(), {1, static_cast<std::uint32_t>(xs.back().size()), 1, 1}, xs.back()));
        dyt.push_back(
            testing::makeTensor(device(), {1, static_cast<std::uint32_t>(dys.back().size()), 1, 1}, dys.back()));
        dw.push_back(testing::makePoisoned(device(), wShape));
        db.push_back(testing::makePoisoned(device(), bShape));
    }
    auto view = [](const Tensor& tensor, std::uint32_t offset, std::uint32_t stride, Shape shape) {
        TensorView v = tensor.view();
        v.offset += offset;
        v.batchStride = stride;
        v.shape = shape;
        return v;
    };
    ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) {
        for (std::uint32_t set = 0; set < 2; ++set) {
            op->record(r, set, view(xt[set], 7, xStride, inShape), view(dyt[set], 2, dyStride, outShape),
                       dw[set].view(), db[set].view());
        }
    }));
    for (std::uint32_t set = 0; set < 2; ++set) {
        // The items, packed, for the reference.
        std::vector<double> x, dy;
        for (std::uint32_t n = 0; n < t.batch; ++n) {
            const auto xi = xs[set].begin() + 7 + std::ptrdiff_t(n) * xStride;
            x.insert(x.end(), xi, xi + std::ptrdiff_t(inShape.perItem()));
            const auto di = dys[set].begin() + 2 + std::ptrdiff_t(n) * dyStride;
            dy.insert(dy.end(), di, di + std::ptrdiff_t(outShape.perItem()));
        }
        const std::vector<double> w(wShape.elements(), 0.0);
        const testing::ConvGradients g = testing::convBackward(c, t.batch, x, w, dy);
        SCOPED_TRACE(fmt::format("set {}", set));
        EXPECT_MATCHES_REFERENCE(testing::download(dw[set]), g.dw, 1e-5);
        EXPECT_MATCHES_REFERENCE(testing::download(db[set]), g.db, 1e-5);
    }
}

INSTANTIATE_TEST_SUITE_P(
    Shapes, Conv2dWeightGradTest,
    ::testing::Values(
        // The shipped network's first layers (5x5 kernels: a block of 3 rows leaves one unused).
        WeightGradCase{"shipped_first", 5, conv(3, 35, 40, 16, 5, 5, 1, 1, 0, 0, 0, 0), std::nullopt},
        WeightGradCase{"paper_kernel", 3, conv(3, 17, 19, 5, 6, 6, 1, 1, 0, 0, 0, 0), std::nullopt},
        WeightGradCase{"strided_padded", 3, conv(4, 13, 11, 7, 3, 5, 2, 3, 1, 2, 2, 1), std::nullopt},
        WeightGradCase{"wide_channels", 2, conv(33, 9, 8, 37, 3, 3, 1, 1, 1, 1, 1, 1), std::nullopt},
        WeightGradCase{"one_by_one", 7, conv(9, 5, 7, 3, 1, 1, 1, 1, 0, 0, 0, 0), std::nullopt},
        // Blocks that do not divide the shapes; more splits than items; three vec4s of channels.
        WeightGradCase{"odd_blocks", 3, conv(5, 10, 13, 11, 4, 3, 1, 1, 2, 1, 0, 2), tiling(3, 3, 5, 5, true)},
        WeightGradCase{"one_row_blocks", 4, conv(3, 9, 12, 6, 3, 2, 1, 2, 0, 1, 1, 0), tiling(1, 1, 3, 2, true)},
        // The storage-buffer reads, and a batch recorded in runs (as on devices with small texel buffers).
        WeightGradCase{"storage", 3, conv(5, 10, 13, 11, 4, 3, 1, 1, 2, 1, 0, 2), tiling(2, 2, 6, 2, false)},
        WeightGradCase{"runs", 5, conv(4, 13, 11, 7, 3, 5, 2, 3, 1, 2, 2, 1), tiling(2, 3, 4, 2, true, 2)}),
    [](const auto& p) { return std::string(p.param.name); });

class Conv2dWeightGradConfigTest : public testing::DeviceTest {};

TEST_F(Conv2dWeightGradConfigTest, RejectsDilation) {
    Conv2dConfig c = conv(2, 9, 9, 3, 3, 3, 1, 1, 0, 0, 0, 0);
    c.dilationH = 2;
    auto op = Conv2dWeightGrad::create(device(), c, "dilated");
    ASSERT_FALSE(op);
    EXPECT_NE(op.error().message.find("dilation"), std::string::npos) << op.error().message;
}

} // namespace
} // namespace vkface
