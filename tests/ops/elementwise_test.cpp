#include "engine/ops/elementwise.hpp"

#include "tests/support/device_fixture.hpp"
#include "tests/support/ops_harness.hpp"
#include "tests/support/reference.hpp"

#include <cmath>

namespace vkface {
namespace {

using ops::BinaryOp;
using ops::Broadcast;

// The op, how its second operand broadcasts, and whether that operand is a constant uploaded with the op or a
// tensor given to record().
struct ElementwiseConfig {
    BinaryOp op = BinaryOp::Add;
    Broadcast broadcast = Broadcast::Same;
    bool constant = false;
    std::uint32_t batch = 3, perItem = 127;
};

// The second operand's shape (as record() takes it) and its value for element (n, i) of the first.
Shape operandShape(const ElementwiseConfig& c) {
    switch (c.broadcast) {
    case Broadcast::Same:
        return {c.batch, c.perItem, 1, 1};
    case Broadcast::Scalar:
        return {1, 1, 1, 1};
    case Broadcast::PerItem:
        return {1, c.perItem, 1, 1};
    case Broadcast::PerBatch:
        return {c.batch, 1, 1, 1};
    }
    return {};
}
double operand(const ElementwiseConfig& c, std::span<const float> b, std::uint32_t n, std::uint32_t i) {
    switch (c.broadcast) {
    case Broadcast::Same:
        return b[std::size_t(n) * c.perItem + i];
    case Broadcast::Scalar:
        return b[0];
    case Broadcast::PerItem:
        return b[i];
    case Broadcast::PerBatch:
        return b[n];
    }
    return 0;
}

testing::Reference elementwiseReference(const ElementwiseConfig& c, std::span<const float> a,
                                        std::span<const float> b) {
    testing::Reference ref;
    for (std::uint32_t n = 0; n < c.batch; ++n) {
        for (std::uint32_t i = 0; i < c.perItem; ++i) {
            const double x = a[std::size_t(n) * c.perItem + i], y = operand(c, b, n, i);
            const double v = c.op == BinaryOp::Add ? x + y : x * y;
            ref.value.push_back(v);
            ref.magnitude.push_back(c.op == BinaryOp::Add ? std::abs(x) + std::abs(y) : std::abs(v));
        }
    }
    return ref;
}

testing::OpOutcome runElementwise(DeviceContext& device, const ElementwiseConfig& c, const std::string& name) {
    const Shape shape{c.batch, c.perItem, 1, 1};
    const auto a = testing::randomUniform(shape.elements(), -2.0f, 2.0f, 91);
    const auto b = testing::randomUniform(operandShape(c).elements(), -2.0f, 2.0f, 92);
    auto op = ops::Elementwise::create(device, c.op, c.broadcast, c.perItem, name);
    if (!op) {
        return testing::failedSetup(op.error().message);
    }
    if (c.constant) {
        EXPECT_TRUE(op->uploadConstant(b));
    }
    std::vector<testing::OpInput> inputs{{shape, a}};
    if (!c.constant) {
        inputs.push_back({operandShape(c), b});
    }
    const Shape outputs[] = {shape};
    auto got = testing::runOp(device, inputs, outputs, [&](Recorder& r, auto in, auto out) {
        if (c.constant) {
            op->record(r, in[0], out[0]);
        } else {
            op->record(r, in[0], in[1], out[0]);
        }
    });
    // Rounded once from exact double inputs: half an ulp.
    return {std::move(got[0]), elementwiseReference(c, a, b), 1e-6};
}

using ElementwiseTest = testing::OpTest<ElementwiseConfig>;

TEST_P(ElementwiseTest, MatchesReference) {
    expectMatches(runElementwise(device(), config(), caseName()));
}

std::vector<testing::OpCase<ElementwiseConfig>> cases() {
    std::vector<testing::OpCase<ElementwiseConfig>> v;
    for (BinaryOp op : {BinaryOp::Add, BinaryOp::Mul}) {
        const std::string name = op == BinaryOp::Add ? "add" : "mul";
        v.push_back({name + "_same", {.op = op, .broadcast = Broadcast::Same}});
        v.push_back({name + "_per_batch", {.op = op, .broadcast = Broadcast::PerBatch}});
        v.push_back({name + "_constant_scalar", {.op = op, .broadcast = Broadcast::Scalar, .constant = true}});
        v.push_back({name + "_constant_per_item", {.op = op, .broadcast = Broadcast::PerItem, .constant = true}});
    }
    // A tensor second operand broadcast as a constant would be (the lowering's choice where it is computed).
    v.push_back({"add_scalar", {.broadcast = Broadcast::Scalar}});
    v.push_back({"mul_per_item", {.op = BinaryOp::Mul, .broadcast = Broadcast::PerItem}});
    v.push_back({"add_one_element", {.batch = 1, .perItem = 1}});
    // Many items of many elements (past one workgroup each).
    v.push_back(
        {"mul_many_items",
         {.op = BinaryOp::Mul, .broadcast = Broadcast::PerItem, .constant = true, .batch = 13, .perItem = 4099}});
    return v;
}

VKFACE_OP_CASES(ElementwiseTest, cases(), Precision::Fp32);

class ElementwiseViews : public testing::DeviceTest {};

// In place on a slice of features (the way a network adds into its own tensor), with the second operand a slice
// of another tensor: the slice holds the result and every element outside it is left as it was.
TEST_F(ElementwiseViews, InPlaceOnSlicesLeavesTheRestAlone) {
    const std::uint32_t batch = 4, width = 19, begin = 6, count = 7;
    const auto x = testing::randomUniform(std::size_t(batch) * width, -3.0f, 3.0f, 93);
    const auto y = testing::randomUniform(std::size_t(batch) * 11, -3.0f, 3.0f, 94);
    auto op = ops::Elementwise::create(device(), BinaryOp::Mul, Broadcast::Same, count, "in place");
    ASSERT_TRUE(op) << op.error().message;
    auto a = testing::makeTensor(device(), {batch, width, 1, 1}, x);
    auto b = testing::makeTensor(device(), {batch, 11, 1, 1}, y);
    const TensorView slice = a.view().features(begin, count), other = b.view().features(3, count);
    ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) { op->record(r, slice, other, slice); }));
    const std::vector<float> got = testing::download(a);
    for (std::uint32_t n = 0; n < batch; ++n) {
        for (std::uint32_t i = 0; i < width; ++i) {
            const float before = x[n * width + i];
            const bool inside = i >= begin && i < begin + count;
            const float want = inside ? before * y[n * 11 + 3 + (i - begin)] : before;
            EXPECT_EQ(got[n * width + i], want) << "item " << n << ", feature " << i << (inside ? "" : " (outside)");
        }
    }
}

// A NaN in either operand reaches the output; nothing clamps or hides it.
TEST_F(ElementwiseViews, NaNInEitherOperandReachesTheOutput) {
    auto op = ops::Elementwise::create(device(), BinaryOp::Add, Broadcast::Same, 3, "nan");
    ASSERT_TRUE(op) << op.error().message;
    const std::vector<testing::OpInput> inputs{{{1, 3, 1, 1}, {std::nanf(""), 1.0f, 2.0f}},
                                               {{1, 3, 1, 1}, {1.0f, std::nanf(""), 2.0f}}};
    const Shape outputs[] = {{1, 3, 1, 1}};
    const auto got = testing::runOp(device(), inputs, outputs,
                                    [&](Recorder& r, auto in, auto out) { op->record(r, in[0], in[1], out[0]); });
    ASSERT_EQ(got[0].size(), 3u);
    EXPECT_TRUE(std::isnan(got[0][0]));
    EXPECT_TRUE(std::isnan(got[0][1]));
    EXPECT_EQ(got[0][2], 4.0f);
}

TEST_F(ElementwiseViews, AConstantOfTheWrongSizeIsAnError) {
    auto op = ops::Elementwise::create(device(), BinaryOp::Add, Broadcast::PerItem, 5, "add");
    ASSERT_TRUE(op) << op.error().message;
    const std::vector<float> three(3, 1.0f);
    auto r = op->uploadConstant(three);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("got 3"), std::string::npos) << r.error().message;
    auto same = ops::Elementwise::create(device(), BinaryOp::Add, Broadcast::Same, 5, "add");
    ASSERT_TRUE(same) << same.error().message;
    EXPECT_FALSE(same->uploadConstant(std::vector<float>(5, 1.0f))) << "a constant must be a scalar or one item";
}

} // namespace
} // namespace vkface
