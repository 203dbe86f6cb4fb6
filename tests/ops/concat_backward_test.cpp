#include "engine/ops/activation_backward.hpp"
#include "engine/ops/concat_backward.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/ops_harness.hpp"
#include "tests/support/reference.hpp"

namespace vkface {
namespace {

class ConcatBackwardTest : public testing::DeviceTest {};

// The gradients of a concatenation's inputs are its output gradient's slices: each view addresses exactly
// its input's elements, and a backward op reads through it in place (a tower's ReLU gradient here).
TEST_F(ConcatBackwardTest, SplitViewsAreTheInputsSlices) {
    const std::uint32_t batch = 3;
    const Shape a{batch, 2, 3, 5}, b{batch, 1, 1, 7}, c{batch, 4, 2, 2};
    const std::uint32_t total = static_cast<std::uint32_t>(a.perItem() + b.perItem() + c.perItem());
    const std::vector<float> g = testing::randomUniform(batch * total, -1, 1, 91);
    auto tg = testing::makeTensor(device(), {batch, total, 1, 1}, g);
    const Shape shapes[] = {a, b, c};
    const std::vector<TensorView> views = ops::concatGradients(tg.view(), shapes);
    ASSERT_EQ(views.size(), 3u);
    std::uint32_t begin = 0;
    for (std::size_t k = 0; k < 3; ++k) {
        EXPECT_EQ(views[k].shape, shapes[k]);
        EXPECT_EQ(views[k].batchStride, total);
        EXPECT_EQ(views[k].offset, begin);
        begin += static_cast<std::uint32_t>(shapes[k].perItem());
    }

    // ReLU's gradient of input b, read from its slice: y > 0 everywhere but element 3.
    std::vector<float> y(b.elements(), 1.0f);
    for (std::uint32_t n = 0; n < batch; ++n) {
        y[n * 7 + 3] = 0.0f;
    }
    auto ty = testing::makeTensor(device(), b, y);
    auto tdx = testing::makePoisoned(device(), b);
    auto op = ops::ActivationBackward::create(device(), ops::ActivationKind::Relu, 7, "tower relu");
    ASSERT_TRUE(op) << op.error().message;
    ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) { op->record(r, ty.view(), views[1], tdx.view()); }));
    const std::vector<float> dx = testing::download(tdx);
    for (std::uint32_t n = 0; n < batch; ++n) {
        for (std::uint32_t i = 0; i < 7; ++i) {
            const float want = i == 3 ? 0.0f : g[n * total + a.perItem() + i];
            EXPECT_EQ(dx[n * 7 + i], want) << n << ", " << i;
        }
    }
}

} // namespace
} // namespace vkface
