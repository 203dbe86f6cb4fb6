// The training ops together on a small network (convolution + ReLU + max pool + fully connected, L2 loss):
// one step's gradients of every parameter against backpropagation composed from the CPU references, and
// AdaGrad training on one small batch fitting it almost exactly.
#include "engine/ops/activation_backward.hpp"
#include "engine/ops/adagrad.hpp"
#include "engine/ops/conv2d_backward.hpp"
#include "engine/ops/fully_connected_backward.hpp"
#include "engine/ops/fully_connected_batched.hpp"
#include "engine/ops/loss.hpp"
#include "engine/ops/maxpool2d.hpp"
#include "engine/ops/maxpool2d_backward.hpp"
#include "engine/ops/weight_init.hpp"
#include "tests/ops/training_reference.hpp"
#include "tests/support/device_fixture.hpp"
#include "tests/support/ops_harness.hpp"

namespace vkface {
namespace {

constexpr std::uint32_t kBatch = 4, kOutputs = 2;

const ops::Conv2dConfig kConv{
    .inChannels = 2, .inHeight = 11, .inWidth = 10, .outChannels = 6, .kernelH = 3, .kernelW = 3, .relu = true};
const ops::MaxPool2dConfig kPool{.channels = 6, .inHeight = kConv.outHeight(), .inWidth = kConv.outWidth()};

// A parameter, its gradient and AdaGrad's accumulator.
struct Param {
    Tensor value, grad, accum;
    std::vector<float> initial;
};

template <class T>
T orFail(Result<T> r) {
    VKFACE_CHECK_MSG(static_cast<bool>(r), r ? "" : r.error().message.c_str());
    return std::move(r).value();
}

struct SmallNetwork {
    explicit SmallNetwork(DeviceContext& device)
        : features(static_cast<std::uint32_t>(kPool.outputShape(1).perItem()))
        , conv(orFail(ops::Conv2dBackward::create(device, kConv, "conv", /*inputGradient=*/false)))
        , pool(orFail(ops::MaxPool2d::create(device, kPool, "pool")))
        , poolBack(orFail(ops::MaxPool2dBackward::create(device, kPool, "pool")))
        , reluBack(orFail(ops::ActivationBackward::create(
              device, ops::ActivationKind::Relu, static_cast<std::uint32_t>(kConv.outputShape(1).perItem()), "relu")))
        , fc(orFail(
              ops::FullyConnectedBatched::create(device, {.inFeatures = features, .outFeatures = kOutputs}, "fc")))
        , fcBack(orFail(
              ops::FullyConnectedBackward::create(device, {.inFeatures = features, .outFeatures = kOutputs}, "fc")))
        , loss(orFail(ops::Loss::create(device, ops::LossKind::L2, kOutputs, "loss")))
        , adagrad(orFail(ops::Adagrad::create(device, ops::kAdagradEpsilon, "adagrad"))) {
        const Shape xShape = kConv.inputShape(kBatch), convShape = kConv.outputShape(kBatch);
        const Shape poolShape = kPool.outputShape(kBatch), outShape{kBatch, kOutputs, 1, 1};
        const std::uint32_t convFanIn = kConv.inChannels * kConv.kernelH * kConv.kernelW;
        inputs = testing::randomUniform(xShape.elements(), -1, 1, 101);
        targets = testing::randomUniform(outShape.elements(), 0, 1, 102);
        x = testing::makeTensor(device, xShape, inputs);
        target = testing::makeTensor(device, outShape, targets);
        auto param = [&](Shape s, std::vector<float> init) {
            return Param{testing::makeTensor(device, s, init), testing::makePoisoned(device, s),
                         testing::makeTensor(device, s, std::vector<float>(s.elements(), 0.0f)), init};
        };
        cw = param({kConv.outChannels, kConv.inChannels, kConv.kernelH, kConv.kernelW},
                   ops::initialWeights(ops::WeightInit::He, std::size_t(kConv.outChannels) * convFanIn, convFanIn,
                                       kConv.outChannels * kConv.kernelH * kConv.kernelW, 1));
        // Biases start off zero here, so that their gradients' effect shows in the first step.
        cb = param({1, kConv.outChannels, 1, 1}, testing::randomUniform(kConv.outChannels, 0, 0.1f, 103));
        fw = param(
            {kOutputs, features, 1, 1},
            ops::initialWeights(ops::WeightInit::Xavier, std::size_t(kOutputs) * features, features, kOutputs, 2));
        fb = param({1, kOutputs, 1, 1}, testing::randomUniform(kOutputs, -0.1f, 0.1f, 104));
        y1 = testing::makePoisoned(device, convShape);
        y2 = testing::makePoisoned(device, poolShape);
        y3 = testing::makePoisoned(device, outShape);
        g3 = testing::makePoisoned(device, outShape);
        g2 = testing::makePoisoned(device, poolShape);
        g1 = testing::makePoisoned(device, convShape);
        value = testing::makePoisoned(device, {1, 1, 1, 1});
    }

    void record(Recorder& r, float rate) const {
        const ops::ConvWeights weights{cw.value.view(), cb.value.view()};
        conv.recordPack(r, {&weights, 1});
        r.computeBarrier();
        conv.recordForward(r, x.view(), 0, y1.view());
        r.computeBarrier();
        pool.record(r, y1.view(), y2.view());
        r.computeBarrier();
        fc.record(r, y2.view(), fw.value.view(), fb.value.view(), y3.view());
        r.computeBarrier();
        loss.record(r, y3.view(), target.view(), g3.view(), value.view());
        r.computeBarrier();
        fcBack.record(r, y2.view(), g3.view(), fw.value.view(), fw.grad.view(), fb.grad.view(), g2.view());
        r.computeBarrier();
        poolBack.record(r, y1.view(), g2.view(), g1.view());
        r.computeBarrier();
        reluBack.record(r, y1.view(), g1.view(), g1.view());
        r.computeBarrier();
        conv.recordWeightGrad(r, x.view(), g1.view(), 0, cw.grad.view(), cb.grad.view());
        r.computeBarrier();
        for (const Param* p : {&cw, &cb, &fw, &fb}) {
            adagrad.record(r, p->value.view(), p->grad.view(), p->accum.view(), rate);
        }
    }

    std::uint32_t features;
    ops::Conv2dBackward conv;
    ops::MaxPool2d pool;
    ops::MaxPool2dBackward poolBack;
    ops::ActivationBackward reluBack;
    ops::FullyConnectedBatched fc;
    ops::FullyConnectedBackward fcBack;
    ops::Loss loss;
    ops::Adagrad adagrad;
    std::vector<float> inputs, targets;
    Tensor x, target, y1, y2, y3, g3, g2, g1, value;
    Param cw, cb, fw, fb;
};

class TrainingStepTest : public testing::DeviceTest {};

// The gradients of one step (taken before the update) of every parameter against the CPU references chained
// by hand: the ops pass each other the right tensors, views and layouts.
TEST_F(TrainingStepTest, OneStepsGradientsMatchComposedReference) {
    SmallNetwork net(device());
    ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) { net.record(r, 0.01f); }));

    using testing::toDouble;
    const auto x = toDouble(net.inputs), cw = toDouble(net.cw.initial), cb = toDouble(net.cb.initial);
    const auto fw = toDouble(net.fw.initial), fb = toDouble(net.fb.initial);
    std::vector<double> a1 = testing::convForward(kConv, kBatch, x, cw, cb);
    for (double& v : a1) {
        v = std::max(v, 0.0);
    }
    const std::vector<double> p1 = testing::maxPoolForward(kPool, kBatch, a1);
    const std::vector<double> out = testing::fcForward(net.features, kOutputs, kBatch, p1, fw, fb);
    const std::vector<double> t = toDouble(net.targets);
    const std::vector<double> gOut = testing::lossGradient(false, out, t);
    const testing::FcGradients fcGrads = testing::fcBackward(net.features, kOutputs, kBatch, p1, fw, gOut);
    testing::Reference ga1 = testing::maxPoolBackward(kPool, kBatch, a1, fcGrads.dx.value);
    for (std::size_t i = 0; i < a1.size(); ++i) {
        if (a1[i] <= 0) {
            ga1.value[i] = 0;
        }
    }
    const testing::ConvGradients convGrads = testing::convBackward(kConv, kBatch, x, cw, ga1.value);

    EXPECT_NEAR(testing::download(net.value)[0], testing::lossValue(false, out, t), 1e-5);
    EXPECT_MATCHES_REFERENCE(testing::download(net.fw.grad), fcGrads.dw, 1e-4);
    EXPECT_MATCHES_REFERENCE(testing::download(net.fb.grad), fcGrads.db, 1e-4);
    EXPECT_MATCHES_REFERENCE(testing::download(net.cw.grad), convGrads.dw, 1e-4);
    EXPECT_MATCHES_REFERENCE(testing::download(net.cb.grad), convGrads.db, 1e-4);
    // And AdaGrad's first step moved every weight by the rate against its gradient's sign.
    const std::vector<float> w = testing::download(net.fw.value);
    for (std::size_t i = 0; i < w.size(); ++i) {
        const double g = fcGrads.dw.value[i];
        EXPECT_NEAR(w[i], net.fw.initial[i] - 0.01 * (g > 0 ? 1 : -1), 1e-6) << i;
    }
}

TEST_F(TrainingStepTest, SmallNetworkFitsASmallBatch) {
    SmallNetwork net(device());
    const std::uint32_t steps = 60;
    std::vector<float> losses;
    for (std::uint32_t step = 0; step < steps; ++step) {
        const auto rate = static_cast<float>(ops::learningRateAt(step, steps, 0.02, 0.005));
        ASSERT_TRUE(testing::runRecorded(device(), [&](Recorder& r) { net.record(r, rate); }));
        losses.push_back(testing::download(net.value)[0]);
    }
    ASSERT_TRUE(std::isfinite(losses.front()) && losses.front() > 0.1f) << losses.front();
    EXPECT_LT(losses.back(), losses.front() * 1e-5f)
        << "first " << losses.front() << ", after " << steps << " steps " << losses.back();
}

} // namespace
} // namespace vkface
