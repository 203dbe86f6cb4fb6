#include "engine/ops/maxpool2d.hpp"
#include "tests/support/cpu_reference.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/ops_harness.hpp"

namespace vkface {
namespace {

using ops::MaxPool2d;
using ops::MaxPool2dConfig;

struct PoolCase {
    MaxPool2dConfig config;
    std::uint32_t batch;
};

testing::OpOutcome runMaxPool(DeviceContext& device, const PoolCase& c, const std::string& name) {
    const Shape in = c.config.inputShape(c.batch);
    const auto x = testing::randomUniform(in.elements(), -3.0f, 3.0f, 31);
    auto op = MaxPool2d::create(device, c.config, name);
    if (!op) {
        return testing::failedSetup(op.error().message);
    }
    const testing::OpInput inputs[] = {{in, x}};
    const Shape outputs[] = {c.config.outputShape(c.batch)};
    auto got = testing::runOp(device, inputs, outputs, [&](Recorder& r, auto i, auto o) { op->record(r, i[0], o[0]); });
    // A maximum is one of its inputs: exact.
    return {std::move(got[0]), testing::maxPool2dReference(c.config, c.batch, x), 0.0};
}

using MaxPool2dTest = testing::OpTest<PoolCase>;

TEST_P(MaxPool2dTest, MatchesReference) {
    expectMatches(runMaxPool(device(), config(), caseName()));
}

MaxPool2dConfig pool(std::uint32_t c, std::uint32_t h, std::uint32_t w, std::uint32_t k, std::uint32_t s) {
    MaxPool2dConfig p;
    p.channels = c, p.inHeight = h, p.inWidth = w, p.kernelH = p.kernelW = k, p.strideH = p.strideW = s;
    return p;
}

std::vector<testing::OpCase<PoolCase>> cases() {
    std::vector<testing::OpCase<PoolCase>> v;
    v.push_back({"paper_2x2_53x60", {pool(32, 53, 60, 2, 2), 1}}); // odd height: floor mode drops the last row
    v.push_back({"paper_2x2_small", {pool(32, 24, 28, 2, 2), 3}});
    MaxPool2dConfig ceil = pool(7, 13, 17, 2, 2);
    ceil.ceilMode = true;
    v.push_back({"ceil_mode_13x17", {ceil, 2}});
    MaxPool2dConfig general = pool(5, 19, 23, 3, 2);
    general.padTop = 1, general.padLeft = 1, general.padBottom = 1, general.padRight = 1;
    v.push_back({"3x3_stride2_pad1", {general, 2}});
    MaxPool2dConfig dilated = pool(3, 15, 14, 2, 1);
    dilated.dilationH = 2, dilated.dilationW = 3;
    v.push_back({"dilated", {dilated, 1}});
    MaxPool2dConfig rect = pool(127, 9, 11, 1, 1);
    rect.kernelH = 3, rect.kernelW = 2, rect.strideH = 3, rect.strideW = 1;
    v.push_back({"rect_127_channels", {rect, 1}});
    return v;
}

VKFACE_OP_CASES(MaxPool2dTest, cases(), Precision::Fp32);

class MaxPool2dErrors : public testing::DeviceTest {};

TEST_F(MaxPool2dErrors, NaNInAWindowGivesNaN) {
    const MaxPool2dConfig c = pool(1, 4, 4, 2, 2);
    auto op = MaxPool2d::create(device(), c, "nan");
    ASSERT_TRUE(op);
    std::vector<float> x(16, 1.0f);
    x[5] = std::nanf(""); // row 1, column 1: the top-left window
    auto input = testing::makeTensor(device(), c.inputShape(1), x);
    auto output = testing::makePoisoned(device(), c.outputShape(1));
    ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) { op->record(r, input.view(), output.view()); }));
    const auto y = testing::download(output);
    EXPECT_TRUE(std::isnan(y[0]));
    EXPECT_EQ(y[1], 1.0f);
    EXPECT_EQ(y[3], 1.0f);
}

TEST_F(MaxPool2dErrors, WindowLargerThanInputIsAnError) {
    auto op = MaxPool2d::create(device(), pool(1, 2, 2, 3, 1), "too big");
    ASSERT_FALSE(op);
}

} // namespace
} // namespace vkface
