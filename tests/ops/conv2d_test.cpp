#include "engine/ops/conv2d.hpp"
#include "tests/support/cpu_reference.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/ops_harness.hpp"

#include <fmt/format.h>

namespace vkface {
namespace {

using ops::Conv2d;
using ops::Conv2dConfig;
using ops::Conv2dTiling;

struct ConvCase {
    Conv2dConfig config;
    std::uint32_t batch;
    Conv2dTiling tiling{.outputsPerRow = 0,
                        .channelVec4s = 0,
                        .workgroupSize = 0,
                        .texelWeights = false,
                        .texelInput = false,
                        .unrollRows = false}; // 0: the op's own choice
};

// The reference uses the fp32 weights, so the precision's tolerance covers the rounding of the stored weights.
testing::OpOutcome runConv(DeviceContext& device, const ConvCase& tc, Precision precision, const std::string& name) {
    Conv2dConfig c = tc.config;
    c.precision = precision;
    const Shape in = c.inputShape(tc.batch);
    const auto x = testing::randomUniform(in.elements(), -1.0f, 1.0f, 21);
    const auto w =
        testing::randomUniform(std::size_t(c.outChannels) * c.inChannels * c.kernelH * c.kernelW, -0.5f, 0.5f, 22);
    const auto b = testing::randomUniform(c.outChannels, -0.5f, 0.5f, 23);
    auto op = tc.tiling.outputsPerRow ? Conv2d::create(device, c, tc.tiling, name) : Conv2d::create(device, c, name);
    if (!op) {
        return testing::failedSetup(op.error().message);
    }
    if (tc.tiling.outputsPerRow) {
        EXPECT_EQ(op->tiling().texelWeights, tc.tiling.texelWeights) << "the case is meant to test that weight path";
        EXPECT_EQ(op->tiling().texelInput, tc.tiling.texelInput) << "the case is meant to test that input path";
        EXPECT_EQ(op->tiling().unrollRows, tc.tiling.unrollRows);
    }
    EXPECT_TRUE(op->upload(w, b));
    const testing::OpInput inputs[] = {{in, x}};
    const Shape outputs[] = {c.outputShape(tc.batch)};
    auto got = testing::runOp(device, inputs, outputs, [&](Recorder& r, auto i, auto o) { op->record(r, i[0], o[0]); });
    return {std::move(got[0]), testing::conv2dReference(c, tc.batch, x, w, b), std::nullopt};
}

// Every case runs with fp32 and with fp16 weight storage.
using Conv2dTest = testing::OpTest<ConvCase>;

TEST_P(Conv2dTest, MatchesReference) {
    expectMatches(runConv(device(), config(), precision(), caseName()));
}

Conv2dConfig conv(std::uint32_t ci, std::uint32_t h, std::uint32_t w, std::uint32_t co, std::uint32_t k,
                  bool relu = false) {
    Conv2dConfig c;
    c.inChannels = ci, c.inHeight = h, c.inWidth = w, c.outChannels = co, c.kernelH = k, c.kernelW = k;
    c.relu = relu;
    return c;
}

std::vector<testing::OpCase<ConvCase>> cases() {
    std::vector<testing::OpCase<ConvCase>> v;
    // The paper's two convolutions at both scales (65x58 and 33x29 inputs, 6x6 kernels).
    v.push_back({"paper_first_65x58", {conv(3, 58, 65, 32, 6, true), 1}});
    v.push_back({"paper_second_30x26", {conv(32, 26, 30, 32, 6, true), 1}});
    v.push_back({"paper_small_scale", {conv(3, 29, 33, 32, 6, true), 2}});
    // Odd shapes: channels not a multiple of 4 or 8, kernels that are not square, a 127-channel input.
    v.push_back({"odd_13x17", {conv(5, 13, 17, 7, 3), 3}});
    v.push_back({"wide_127_channels", {conv(127, 9, 11, 13, 3, true), 1}});
    Conv2dConfig rect = conv(3, 17, 13, 9, 1);
    rect.kernelH = 5, rect.kernelW = 2;
    v.push_back({"rect_kernel", {rect, 2}});
    Conv2dConfig strided = conv(4, 19, 23, 6, 3);
    strided.strideH = 2, strided.strideW = 3, strided.padTop = 1, strided.padLeft = 2, strided.padBottom = 2,
    strided.padRight = 0;
    v.push_back({"stride_pad", {strided, 2}});
    Conv2dConfig dilated = conv(3, 15, 16, 5, 3, true);
    dilated.dilationH = 2, dilated.dilationW = 3, dilated.padTop = dilated.padBottom = 2;
    dilated.padLeft = dilated.padRight = 3;
    v.push_back({"dilated_same", {dilated, 1}});
    v.push_back({"one_by_one", {conv(1, 1, 1, 1, 1), 5}});
    // A fused max pool (the paper's conv -> ReLU -> 2x2 pool), on the paper's first layer, on odd sizes that
    // leave a row and a column out, a rectangular window, and a pool without a ReLU (negative maxima).
    auto pooled = [&](Conv2dConfig c, std::uint32_t ph, std::uint32_t pw) {
        c.poolH = ph, c.poolW = pw;
        return c;
    };
    v.push_back({"paper_first_pooled", {pooled(conv(3, 58, 65, 32, 6, true), 2, 2), 1}});
    v.push_back({"paper_small_pooled", {pooled(conv(3, 29, 33, 32, 6, true), 2, 2), 2}});
    v.push_back({"pooled_odd_13x17", {pooled(conv(5, 13, 17, 7, 3, true), 2, 2), 3}});
    v.push_back({"pooled_3x2_no_relu", {pooled(conv(3, 16, 19, 9, 2), 3, 2), 2}});
    Conv2dConfig padPool = pooled(conv(4, 11, 12, 5, 3, true), 2, 2);
    padPool.padTop = padPool.padLeft = padPool.padBottom = padPool.padRight = 1;
    v.push_back({"pooled_padded", {padPool, 1}});
    // Explicit tilings, so every blocking the tuner may pick is checked on an awkward shape.
    for (std::uint32_t ox : {1u, 3u, 8u}) {
        for (std::uint32_t ocv : {1u, 2u, 3u}) {
            // Weights through texel fetches, or (with two vec4s of channels) storage-buffer loads; the kernel's
            // rows looped over or unrolled.
            const bool texel = ocv != 2, unrolled = ox != 1;
            v.push_back(
                {fmt::format("tiling_{}x{}_{}{}", ox, ocv, texel ? "texel" : "storage", unrolled ? "_unrolled" : ""),
                 {conv(6, 11, 21, 13, 4, true), 2, {ox, ocv, 0, texel, texel, unrolled}}});
        }
    }
    for (std::uint32_t ox : {2u, 6u}) {
        for (bool texel : {true, false}) {
            v.push_back({fmt::format("tiling_pooled_{}_{}", ox, texel ? "texel" : "storage"),
                         {pooled(conv(6, 12, 21, 13, 4, true), 2, 2), 2, {ox, 2, 0, texel, texel, ox == 6}}});
        }
    }
    // Unrolled rows with stride, padding and dilation (which their few input channels would not choose).
    v.push_back({"stride_pad_unrolled",
                 {strided, 2,
                  Conv2dTiling{.outputsPerRow = 4,
                               .channelVec4s = 1,
                               .workgroupSize = 0,
                               .texelWeights = true,
                               .texelInput = true,
                               .unrollRows = true}}});
    v.push_back({"dilated_same_unrolled",
                 {dilated, 1,
                  Conv2dTiling{.outputsPerRow = 4,
                               .channelVec4s = 2,
                               .workgroupSize = 0,
                               .texelWeights = true,
                               .texelInput = true,
                               .unrollRows = true}}});
    return v;
}

VKFACE_OP_CASES(Conv2dTest, cases(), Precision::Fp32, Precision::Fp16);

class Conv2dErrors : public testing::DeviceTest {};

TEST_F(Conv2dErrors, KernelLargerThanInputIsAnError) {
    auto op = Conv2d::create(device(), conv(3, 4, 4, 8, 6), "too small");
    ASSERT_FALSE(op);
    EXPECT_NE(op.error().message.find("does not fit"), std::string::npos) << op.error().message;
}

TEST_F(Conv2dErrors, WrongWeightCountIsAnError) {
    auto op = Conv2d::create(device(), conv(3, 8, 8, 4, 3), "conv");
    ASSERT_TRUE(op);
    const std::vector<float> w(10, 0.0f);
    auto r = op->upload(w, {});
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("expected (4x3x3x3)"), std::string::npos) << r.error().message;
}

// Items that start at odd offsets of a wider buffer (a slice of another tensor): a texel view starts at an
// aligned offset before them and the kernel counts from there, with either way of reading the input.
TEST_F(Conv2dErrors, InputItemsAtOddOffsetsOfAWiderBuffer) {
    const Conv2dConfig c = conv(3, 9, 11, 5, 3, true);
    const std::uint32_t batch = 3, perItem = c.inputShape(1).elements(), stride = perItem + 7, offset = 5;
    const auto x = testing::randomUniform(std::size_t(batch) * perItem, -1.0f, 1.0f, 31);
    const auto w = testing::randomUniform(std::size_t(5) * 3 * 9, -0.5f, 0.5f, 32);
    const auto b = testing::randomUniform(5, -0.5f, 0.5f, 33);
    std::vector<float> wide(offset + std::size_t(batch) * stride, std::nanf(""));
    for (std::uint32_t n = 0; n < batch; ++n) {
        std::copy_n(x.begin() + std::ptrdiff_t(n) * perItem, perItem,
                    wide.begin() + offset + std::ptrdiff_t(n) * stride);
    }
    auto buffer = testing::makeTensor(device(), {1, std::uint32_t(wide.size()), 1, 1}, wide);
    TensorView in = buffer.view();
    in.offset = offset, in.batchStride = stride, in.shape = c.inputShape(batch);
    for (bool texel : {true, false}) {
        auto op = Conv2d::create(
            device(), c,
            Conv2dTiling{
                .outputsPerRow = 4, .channelVec4s = 1, .workgroupSize = 0, .texelWeights = true, .texelInput = texel},
            texel ? "texel input" : "storage input");
        ASSERT_TRUE(op);
        ASSERT_TRUE(op->upload(w, b));
        auto output = testing::makePoisoned(device(), c.outputShape(batch));
        ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) { op->record(r, in, output.view()); }));
        EXPECT_MATCHES_REFERENCE(testing::download(output), testing::conv2dReference(c, batch, x, w, b), 1e-5);
    }
}

TEST_F(Conv2dErrors, NaNInputReachesTheOutput) {
    // A NaN must show, not vanish into a ReLU: the network's output would otherwise look valid.
    const Conv2dConfig c = conv(2, 5, 5, 4, 3, true);
    auto op = Conv2d::create(device(), c, "nan");
    ASSERT_TRUE(op);
    ASSERT_TRUE(op->upload(std::vector<float>(4 * 2 * 9, 0.25f), std::vector<float>(4, 0.0f)));
    std::vector<float> x(2 * 25, 1.0f);
    x[12] = std::nanf("");
    auto input = testing::makeTensor(device(), c.inputShape(1), x);
    auto output = testing::makePoisoned(device(), c.outputShape(1));
    ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) { op->record(r, input.view(), output.view()); }));
    const auto y = testing::download(output);
    EXPECT_TRUE(std::isnan(y[4])) << "the centre output sees the NaN";
}

TEST_F(Conv2dErrors, NaNWinsTheFusedPool) {
    // As in the unfused max pool, a NaN anywhere in a window makes that pooled output NaN.
    Conv2dConfig c = conv(2, 6, 6, 4, 3, true);
    c.poolH = c.poolW = 2;
    auto op = Conv2d::create(device(), c, "nan pooled");
    ASSERT_TRUE(op);
    ASSERT_TRUE(op->upload(std::vector<float>(4 * 2 * 9, 0.25f), std::vector<float>(4, 0.0f)));
    std::vector<float> x(2 * 36, 1.0f);
    x[0] = std::nanf(""); // feeds only the convolution's output (0, 0) of each channel
    auto input = testing::makeTensor(device(), c.inputShape(1), x);
    auto output = testing::makePoisoned(device(), c.outputShape(1));
    ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) { op->record(r, input.view(), output.view()); }));
    const auto y = testing::download(output);
    ASSERT_EQ(y.size(), 4u * 2 * 2);
    for (std::uint32_t ch = 0; ch < 4; ++ch) {
        EXPECT_TRUE(std::isnan(y[ch * 4])) << "channel " << ch << ": the window holding the NaN";
        for (std::uint32_t i = 1; i < 4; ++i) {
            EXPECT_FLOAT_EQ(y[ch * 4 + i], 0.25f * 18) << "channel " << ch << ", output " << i;
        }
    }
}

TEST_F(Conv2dErrors, PoolLargerThanTheOutputIsAnError) {
    Conv2dConfig c = conv(1, 5, 5, 4, 3);
    c.poolH = c.poolW = 4;
    auto op = Conv2d::create(device(), c, "pool too large");
    ASSERT_FALSE(op);
    EXPECT_NE(op.error().message.find("max pool does not fit"), std::string::npos) << op.error().message;
}

// Several convolutions of the same shapes on different inputs (the towers of frame t and frame t-k), each with
// the weight set it names, in one dispatch when their tensors share buffers: inputs and outputs at odd offsets
// of two wide buffers, batch 2, with every way of reading the input and with rows unrolled and a fused pool.
struct InstanceCase {
    Conv2dConfig config;
    Conv2dTiling tiling;
};

using Conv2dInstances = testing::OpTest<InstanceCase>;

TEST_P(Conv2dInstances, ShareOneDispatchAndMatchTheReference) {
    const InstanceCase& tc = config();
    Conv2dConfig c = tc.config;
    c.weightSets = 2;
    c.precision = precision();
    const std::uint32_t batch = 2, instances = 3;
    const std::uint32_t inItems = c.inputShape(batch).elements(), outItems = c.outputShape(batch).elements();
    const std::size_t perSet = std::size_t(c.outChannels) * c.inChannels * c.kernelH * c.kernelW;
    const auto w = testing::randomUniform(perSet * 2, -0.5f, 0.5f, 41);
    const auto b = testing::randomUniform(std::size_t(c.outChannels) * 2, -0.5f, 0.5f, 42);
    const std::uint32_t sets[instances] = {1, 0, 1};
    // Instance i's input at 3 + i * (inItems + 5): odd offsets, NaN in the gaps, which a stray read would show.
    std::vector<float> wideIn(3 + std::size_t(instances) * (inItems + 5), std::nanf(""));
    std::vector<std::vector<float>> x;
    for (std::uint32_t i = 0; i < instances; ++i) {
        x.push_back(testing::randomUniform(inItems, -1.0f, 1.0f, 43 + i));
        std::copy(x[i].begin(), x[i].end(), wideIn.begin() + 3 + std::ptrdiff_t(i) * (inItems + 5));
    }
    auto in = testing::makeTensor(device(), {1, std::uint32_t(wideIn.size()), 1, 1}, wideIn);
    const std::uint32_t outStride = outItems + 9;
    auto out = testing::makePoisoned(device(), {1, 7 + instances * outStride, 1, 1});
    std::vector<Conv2d::Instance> views;
    for (std::uint32_t i = 0; i < instances; ++i) {
        TensorView iv = in.view(), ov = out.view();
        iv.offset = 3 + i * (inItems + 5), iv.shape = c.inputShape(batch), iv.batchStride = inItems / batch;
        ov.offset = 7 + i * outStride, ov.shape = c.outputShape(batch), ov.batchStride = outItems / batch;
        views.push_back({iv, ov, sets[i]});
    }
    auto op = Conv2d::create(device(), c, tc.tiling, caseName());
    ASSERT_TRUE(op) << op.error().message;
    ASSERT_TRUE(op->upload(w, b));
    std::size_t dispatches = 0;
    ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) {
        op->record(r, views);
        dispatches = r.dispatchCount();
    }));
    EXPECT_EQ(dispatches, 1u) << "instances in shared buffers go in one dispatch";
    const std::vector<float> y = testing::download(out);
    Conv2dConfig one = c;
    one.weightSets = 1;
    for (std::uint32_t i = 0; i < instances; ++i) {
        const std::vector<float> got(y.begin() + 7 + std::ptrdiff_t(i) * outStride,
                                     y.begin() + 7 + std::ptrdiff_t(i) * outStride + outItems);
        const std::span<const float> ws(w.data() + sets[i] * perSet, perSet);
        const std::span<const float> bs(b.data() + sets[i] * c.outChannels, c.outChannels);
        SCOPED_TRACE(fmt::format("instance {} (weight set {})", i, sets[i]));
        expectMatches({got, testing::conv2dReference(one, batch, x[i], ws, bs), std::nullopt});
    }
}

std::vector<testing::OpCase<InstanceCase>> instanceCases() {
    Conv2dConfig pooled = conv(3, 13, 17, 7, 3, true);
    pooled.poolH = pooled.poolW = 2;
    Conv2dConfig padded = conv(6, 9, 11, 5, 3, true);
    padded.padTop = padded.padLeft = padded.padBottom = padded.padRight = 1;
    padded.strideW = 2;
    return {
        {"texel_rows_pooled",
         {pooled, Conv2dTiling{.outputsPerRow = 4,
                               .channelVec4s = 2,
                               .workgroupSize = 0,
                               .texelWeights = true,
                               .texelInput = true,
                               .unrollRows = false}}},
        {"storage_pooled",
         {pooled, Conv2dTiling{.outputsPerRow = 4,
                               .channelVec4s = 1,
                               .workgroupSize = 0,
                               .texelWeights = false,
                               .texelInput = false,
                               .unrollRows = false}}},
        {"texel_unrolled_padded_strided",
         {padded, Conv2dTiling{.outputsPerRow = 4,
                               .channelVec4s = 2,
                               .workgroupSize = 0,
                               .texelWeights = true,
                               .texelInput = true,
                               .unrollRows = true}}},
        {"storage_unrolled_padded_strided",
         {padded, Conv2dTiling{.outputsPerRow = 2,
                               .channelVec4s = 1,
                               .workgroupSize = 0,
                               .texelWeights = true,
                               .texelInput = false,
                               .unrollRows = true}}},
    };
}
VKFACE_OP_CASES(Conv2dInstances, instanceCases(), Precision::Fp32, Precision::Fp16);

// Instances whose inputs live in different buffers cannot share bindings: each gets its own dispatch.
TEST_F(Conv2dErrors, InstancesInSeparateBuffersGetTheirOwnDispatches) {
    Conv2dConfig c = conv(4, 7, 9, 6, 3, true);
    c.weightSets = 2;
    const auto w = testing::randomUniform(std::size_t(2) * 6 * 4 * 9, -0.5f, 0.5f, 51);
    const auto x0 = testing::randomUniform(4 * 7 * 9, -1.0f, 1.0f, 52);
    const auto x1 = testing::randomUniform(4 * 7 * 9, -1.0f, 1.0f, 53);
    auto op = Conv2d::create(device(), c, "separate");
    ASSERT_TRUE(op);
    ASSERT_TRUE(op->upload(w, {}));
    auto in0 = testing::makeTensor(device(), c.inputShape(1), x0);
    auto in1 = testing::makeTensor(device(), c.inputShape(1), x1);
    auto out0 = testing::makePoisoned(device(), c.outputShape(1));
    auto out1 = testing::makePoisoned(device(), c.outputShape(1));
    const Conv2d::Instance views[] = {{in0.view(), out0.view(), 1}, {in1.view(), out1.view(), 0}};
    std::size_t dispatches = 0;
    ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) {
        op->record(r, views);
        dispatches = r.dispatchCount();
    }));
    EXPECT_EQ(dispatches, 2u);
    Conv2dConfig one = c;
    one.weightSets = 1;
    const std::size_t perSet = 6 * 4 * 9;
    EXPECT_MATCHES_REFERENCE(testing::download(out0),
                             testing::conv2dReference(one, 1, x0, std::span(w).subspan(perSet, perSet), {}), 1e-5);
    EXPECT_MATCHES_REFERENCE(testing::download(out1),
                             testing::conv2dReference(one, 1, x1, std::span(w).subspan(0, perSet), {}), 1e-5);
}

TEST_F(Conv2dErrors, Int8WeightsAreAnError) {
    Conv2dConfig c = conv(3, 9, 9, 8, 3);
    c.precision = Precision::Int8;
    auto op = Conv2d::create(device(), c, "int8");
    ASSERT_FALSE(op);
    EXPECT_NE(op.error().message.find("fp32 or fp16"), std::string::npos) << op.error().message;
}

// fp16 storage rounds each weight to the nearest half: a weight that is exactly a half comes through exactly,
// so the output equals the fp32 result of the same weights (and differs from unrounded ones).
TEST_F(Conv2dErrors, Fp16WeightsAreTheNearestHalves) {
    Conv2dConfig c = conv(2, 5, 6, 5, 3);
    std::vector<float> w = testing::randomUniform(5 * 2 * 9, -0.5f, 0.5f, 61);
    for (float& v : w) {
        v = fromHalf(toHalf(v));
    }
    const auto x = testing::randomUniform(2 * 5 * 6, -1.0f, 1.0f, 62);
    const auto b = testing::randomUniform(5, -0.5f, 0.5f, 63);
    c.precision = Precision::Fp16;
    auto op = Conv2d::create(device(), c, "halves");
    ASSERT_TRUE(op) << op.error().message;
    ASSERT_TRUE(op->upload(w, b));
    auto input = testing::makeTensor(device(), c.inputShape(1), x);
    auto output = testing::makePoisoned(device(), c.outputShape(1));
    ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) { op->record(r, input.view(), output.view()); }));
    EXPECT_MATCHES_REFERENCE(testing::download(output), testing::conv2dReference(c, 1, x, w, b), 1e-5);
    EXPECT_LT(op->weightBytes(), std::size_t(8 * 2 * 9 * 4)) << "fp16 weights take half the bytes of fp32";
}

// The default tiling cuts a row into the fewest blocks of at most 14 columns with a pool, 25 without, of equal
// width (the last may be narrower), rounded up to whole pool windows: the paper's pooled layers get 12 and 14
// columns, the others their whole row; 8 channels, or 16 for an unpooled row of 16 or fewer, never more than
// the layer has (in fours).
TEST_F(Conv2dErrors, DefaultTilingCutsRowsIntoEvenBlocks) {
    auto pooled = [](Conv2dConfig c) {
        c.poolH = c.poolW = 2;
        return c;
    };
    // The paper's layers (and a few channels): whole pool windows, and never more channel groups than the layer
    // has output channels.
    for (const Conv2dConfig& c :
         {conv(32, 26, 30, 32, 6, true), pooled(conv(3, 58, 65, 32, 6, true)), pooled(conv(3, 29, 33, 32, 6, true)),
          conv(32, 12, 14, 32, 6, true), conv(32, 12, 14, 5, 6, true), conv(3, 12, 40, 3, 6, true)}) {
        const Conv2dTiling t = ops::conv2dTiling(c, device());
        SCOPED_TRACE(fmt::format("{} columns, {} channels", c.usedWidth(), c.outChannels));
        EXPECT_EQ(t.outputsPerRow % c.poolW, 0u);
        EXPECT_LE(t.outputsPerRow, c.usedWidth() + c.poolW - 1);
        EXPECT_LE(t.channelVec4s, (c.outChannels + 3) / 4);
    }
    for (std::uint32_t pool : {1u, 2u, 3u}) {
        const std::uint32_t most = pool == 1 ? 25 : 14;
        for (std::uint32_t width = 1; width <= 100; ++width) {
            Conv2dConfig c = conv(4, 3 * pool, width * pool + 2, 8, 3);
            c.poolH = c.poolW = pool;
            const std::uint32_t used = c.usedWidth();
            const Conv2dTiling t = ops::conv2dTiling(c, device());
            SCOPED_TRACE(fmt::format("{} columns used, pool {}", used, pool));
            ASSERT_GT(t.outputsPerRow, 0u);
            EXPECT_EQ(t.outputsPerRow % pool, 0u) << "whole pool windows";
            EXPECT_LE(t.channelVec4s, 2u) << "8 output channels hold 2 vec4s";
            const std::uint32_t blocks = (used + t.outputsPerRow - 1) / t.outputsPerRow;
            // At most `most` columns a block, rounded up to whole windows (which can only save a block).
            EXPECT_LE(t.outputsPerRow, most + pool - 1);
            EXPECT_LE(blocks, (used + most - 1) / most) << "the fewest blocks of at most " << most << " columns";
            if (pool <= 2) {
                EXPECT_EQ(blocks, (used + most - 1) / most);
            }
            EXPECT_LT(t.outputsPerRow, (used + blocks - 1) / blocks + pool) << "blocks of equal width";
        }
    }
}

TEST_F(Conv2dErrors, WeightSetsOutOfRangeAreAnError) {
    for (std::uint32_t sets : {0u, 5u}) {
        Conv2dConfig c = conv(1, 5, 5, 4, 3);
        c.weightSets = sets;
        auto op = Conv2d::create(device(), c, "sets");
        ASSERT_FALSE(op);
        EXPECT_NE(op.error().message.find("weight sets"), std::string::npos) << op.error().message;
    }
}

} // namespace
} // namespace vkface
