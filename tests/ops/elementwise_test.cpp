#include "engine/ops/elementwise.hpp"

#include "tests/support/device_fixture.hpp"
#include "tests/support/ops_harness.hpp"
#include "tests/support/reference.hpp"

#include <cmath>
#include <fmt/format.h>

namespace vkface {
namespace {

using ops::BinaryOp;
using ops::Broadcast;

// One case: the op, how its second operand broadcasts, and whether that operand is a constant uploaded with
// the op or a tensor given to record(); every case runs at odd shapes against a double-precision reference.
struct ElementwiseCase {
    std::string name;
    BinaryOp op = BinaryOp::Add;
    Broadcast broadcast = Broadcast::Same;
    bool constant = false;
    std::uint32_t batch = 3, perItem = 127;
};

// The second operand's values for each element (n, i) of the first.
double operand(const ElementwiseCase& c, std::span<const float> b, std::uint32_t n, std::uint32_t i) {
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

std::size_t operandSize(const ElementwiseCase& c) {
    switch (c.broadcast) {
    case Broadcast::Same:
        return std::size_t(c.batch) * c.perItem;
    case Broadcast::Scalar:
        return 1;
    case Broadcast::PerItem:
        return c.perItem;
    case Broadcast::PerBatch:
        return c.batch;
    }
    return 0;
}

class ElementwiseTest : public testing::DeviceTest, public ::testing::WithParamInterface<ElementwiseCase> {};

TEST_P(ElementwiseTest, MatchesReference) {
    const ElementwiseCase& c = GetParam();
    const auto a = testing::randomUniform(std::size_t(c.batch) * c.perItem, -2.0f, 2.0f, 91);
    const auto b = testing::randomUniform(operandSize(c), -2.0f, 2.0f, 92);
    auto op = ops::Elementwise::create(device(), c.op, c.broadcast, c.perItem, c.name);
    ASSERT_TRUE(op) << op.error().message;
    if (c.constant) {
        ASSERT_TRUE(op->uploadConstant(b));
    }
    testing::Reference ref;
    for (std::uint32_t n = 0; n < c.batch; ++n) {
        for (std::uint32_t i = 0; i < c.perItem; ++i) {
            const double x = a[std::size_t(n) * c.perItem + i], y = operand(c, b, n, i);
            const double v = c.op == BinaryOp::Add ? x + y : x * y;
            ref.value.push_back(v);
            ref.magnitude.push_back(c.op == BinaryOp::Add ? std::abs(x) + std::abs(y) : std::abs(v));
        }
    }
    auto input = testing::makeTensor(device(), {c.batch, c.perItem, 1, 1}, a);
    auto output = testing::makePoisoned(device(), {c.batch, c.perItem, 1, 1});
    if (c.constant) {
        ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) { op->record(r, input.view(), output.view()); }));
    } else {
        const Shape bShape{c.batch, c.broadcast == Broadcast::PerBatch ? 1u : c.perItem, 1, 1};
        auto second = testing::makeTensor(device(), bShape, b);
        ASSERT_TRUE(testing::runRecorded(
            device(), [&](Recorder& r) { op->record(r, input.view(), second.view(), output.view()); }));
    }
    EXPECT_MATCHES_REFERENCE(testing::download(output), ref, 1e-6);
}

std::vector<ElementwiseCase> cases() {
    std::vector<ElementwiseCase> v;
    for (BinaryOp op : {BinaryOp::Add, BinaryOp::Mul}) {
        const std::string name = op == BinaryOp::Add ? "add" : "mul";
        v.push_back({name + "_same", op, Broadcast::Same, false});
        v.push_back({name + "_per_batch", op, Broadcast::PerBatch, false});
        v.push_back({name + "_constant_scalar", op, Broadcast::Scalar, true});
        v.push_back({name + "_constant_per_item", op, Broadcast::PerItem, true});
    }
    v.push_back({"add_one_element", BinaryOp::Add, Broadcast::Same, false, 1, 1});
    v.push_back({"mul_many_items", BinaryOp::Mul, Broadcast::PerItem, true, 13, 4099});
    return v;
}

INSTANTIATE_TEST_SUITE_P(Cases, ElementwiseTest, ::testing::ValuesIn(cases()),
                         [](const auto& p) { return p.param.name; });

class ElementwiseErrors : public testing::DeviceTest {};

TEST_F(ElementwiseErrors, AConstantOfTheWrongSizeIsAnError) {
    auto op = ops::Elementwise::create(device(), BinaryOp::Add, Broadcast::PerItem, 5, "add");
    ASSERT_TRUE(op) << op.error().message;
    const std::vector<float> three(3, 1.0f);
    auto r = op->uploadConstant(three);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("got 3"), std::string::npos) << r.error().message;
}

} // namespace
} // namespace vkface
