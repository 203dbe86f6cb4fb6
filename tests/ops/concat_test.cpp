#include "engine/ops/concat.hpp"
#include "engine/ops/conv2d.hpp"
#include "tests/support/cpu_reference.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/ops_harness.hpp"

namespace vkface {
namespace {

class ConcatTest : public testing::DeviceTest {};

// Two convolutions write their outputs straight into their channel ranges of one tensor: no copy.
TEST_F(ConcatTest, ProducersWriteInPlace) {
    constexpr std::uint32_t kBatch = 3;
    ops::Conv2dConfig a;
    a.inChannels = 3, a.inHeight = 11, a.inWidth = 13, a.outChannels = 5, a.kernelH = a.kernelW = 3;
    ops::Conv2dConfig b = a;
    b.outChannels = 7;
    const auto x = testing::randomUniform(a.inputShape(kBatch).elements(), -1.0f, 1.0f, 81);
    const auto wa = testing::randomUniform(5 * 3 * 9, -1.0f, 1.0f, 82);
    const auto wb = testing::randomUniform(7 * 3 * 9, -1.0f, 1.0f, 83);
    auto convA = ops::Conv2d::create(device(), a, "a");
    auto convB = ops::Conv2d::create(device(), b, "b");
    ASSERT_TRUE(convA && convB);
    ASSERT_TRUE(convA->upload(wa, {}));
    ASSERT_TRUE(convB->upload(wb, {}));

    auto input = testing::makeTensor(device(), a.inputShape(kBatch), x);
    auto joined = testing::makePoisoned(device(), {kBatch, 12, a.outHeight(), a.outWidth()});
    const Shape shapes[] = {a.outputShape(kBatch), b.outputShape(kBatch)};
    const auto slices = ops::concatSlices(joined.view(), shapes);
    ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) {
        convA->record(r, input.view(), slices[0]);
        convB->record(r, input.view(), slices[1]);
    }));
    const auto y = testing::download(joined);
    const auto ra = testing::conv2dReference(a, kBatch, x, wa, {});
    const auto rb = testing::conv2dReference(b, kBatch, x, wb, {});
    // The reference of the concatenation, item by item: a's channels, then b's.
    testing::Reference ref;
    const std::size_t pa = shapes[0].perItem(), pb = shapes[1].perItem();
    for (std::uint32_t n = 0; n < kBatch; ++n) {
        ref.value.insert(ref.value.end(), ra.value.begin() + n * pa, ra.value.begin() + (n + 1) * pa);
        ref.magnitude.insert(ref.magnitude.end(), ra.magnitude.begin() + n * pa, ra.magnitude.begin() + (n + 1) * pa);
        ref.value.insert(ref.value.end(), rb.value.begin() + n * pb, rb.value.begin() + (n + 1) * pb);
        ref.magnitude.insert(ref.magnitude.end(), rb.magnitude.begin() + n * pb, rb.magnitude.begin() + (n + 1) * pb);
    }
    EXPECT_MATCHES_REFERENCE(y, ref, 1e-5);
}

TEST_F(ConcatTest, CopyKernelFillsSlicesOfOddSizes) {
    constexpr std::uint32_t kBatch = 4;
    const Shape shapes[] = {{kBatch, 3, 5, 7}, {kBatch, 13, 1, 1}, {kBatch, 1, 2, 9}};
    std::vector<Tensor> inputs;
    std::vector<std::vector<float>> data;
    std::uint32_t total = 0;
    for (std::size_t i = 0; i < 3; ++i) {
        data.push_back(testing::randomUniform(shapes[i].elements(), -5.0f, 5.0f, 90 + std::uint32_t(i)));
        inputs.push_back(testing::makeTensor(device(), shapes[i], data.back()));
        total += static_cast<std::uint32_t>(shapes[i].perItem());
    }
    auto joined = testing::makePoisoned(device(), {kBatch, total, 1, 1});
    auto concat = ops::Concat::create(device(), "concat");
    ASSERT_TRUE(concat);
    const auto slices = ops::concatSlices(joined.view(), shapes);
    ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) {
        for (std::size_t i = 0; i < 3; ++i) {
            concat->record(r, inputs[i].view(), slices[i]);
        }
    }));
    const auto y = testing::download(joined);
    std::size_t k = 0;
    for (std::uint32_t n = 0; n < kBatch; ++n) {
        for (std::size_t i = 0; i < 3; ++i) {
            const std::size_t per = shapes[i].perItem();
            for (std::size_t j = 0; j < per; ++j, ++k) {
                ASSERT_EQ(y[k], data[i][n * per + j]) << "item " << n << " input " << i << " element " << j;
            }
        }
    }
}

} // namespace
} // namespace vkface
