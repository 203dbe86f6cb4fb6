// vkface train-bench: one training step of the mouth expression network's shape (forward, L2 loss, backward,
// AdaGrad) on a batch of random frames, with the engine's training ops, timed (wall clock of each step's
// recording, submission and wait), medians printed. Its peer: tools/peers/train_step_torch.py, the same
// network and step in PyTorch. Before timing, the step is checked: with a small learning rate, the loss of a repeated
// batch must fall at every step.
//
// Per frame (now, past) and scale (3x58x65, 3x29x33) a tower conv 6x6 -> ReLU -> max pool 2x2 -> conv 6x6 ->
// ReLU; the towers concatenated -> FC -> ReLU -> FC -> ReLU -> FC. `--shapes shipped` takes the input sizes and
// kernel of the shipped configuration instead (3x35x40, 3x18x20, 5x5; face::shippedConfig).
#include "engine/ops/activation_backward.hpp"
#include "engine/ops/adagrad.hpp"
#include "engine/ops/concat_backward.hpp"
#include "engine/ops/conv2d_backward.hpp"
#include "engine/ops/fully_connected_backward.hpp"
#include "engine/ops/fully_connected_batched.hpp"
#include "engine/ops/loss.hpp"
#include "engine/ops/maxpool2d.hpp"
#include "engine/ops/maxpool2d_backward.hpp"
#include "engine/ops/weight_init.hpp"
#include "engine/profiler.hpp"
#include "face/networks.hpp"
#include "tools/commands.hpp"
#include "tools/lib/step_profile.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <map>
#include <random>

namespace vkface::tools {

namespace {

struct TrainBenchOptions {
    std::uint32_t filters = 32;
    std::uint32_t hidden = 1000;
    std::uint32_t outputs = 50;
    std::uint32_t batch = 64;
    int steps = 7;
    bool profile = false;
    std::string shapes = "paper"; // the configuration whose input sizes and kernel the towers take
};

// A parameter's storage: a plain buffer, since the paper configuration's first fully connected matrix (150 MB)
// is larger than a Tensor may be (one binding); the ops bind it in chunks.
class ParamBuffer {
public:
    static Result<ParamBuffer> create(DeviceContext& device, Shape shape, std::string_view name) {
        ParamBuffer p;
        p.shape_ = shape;
        VKFACE_ASSIGN(p.buffer_, Buffer::create(device, shape.elements() * 4, kStorageUsage, MemoryUse::Device, name));
        return p;
    }
    Result<void> upload(DeviceContext& device, std::span<const float> values) const {
        return uploadBytes(device, buffer_, 0, std::as_bytes(values));
    }
    TensorView view() const {
        return TensorView{.buffer = buffer_.handle(),
                          .bufferBytes = buffer_.allocatedSize(),
                          .batchStride = static_cast<std::uint32_t>(shape_.perItem()),
                          .shape = shape_};
    }
    const Shape& shape() const { return shape_; }

private:
    Shape shape_;
    Buffer buffer_;
};

// A parameter, its gradient and AdaGrad's accumulator.
struct Param {
    ParamBuffer value, grad, accum;
};

Result<Param> makeParam(DeviceContext& device, Shape shape, const std::vector<float>& init, std::string_view name) {
    Param p;
    VKFACE_ASSIGN(p.value, ParamBuffer::create(device, shape, name));
    VKFACE_ASSIGN(p.grad, ParamBuffer::create(device, shape, name));
    VKFACE_ASSIGN(p.accum, ParamBuffer::create(device, shape, name));
    VKFACE_TRY(p.value.upload(device, init));
    VKFACE_TRY(p.accum.upload(device, std::vector<float>(shape.elements(), 0.0f)));
    return p;
}

std::vector<float> uniform(std::size_t count, std::uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> dist(0.0f, 1.0f);
    std::vector<float> v(count);
    for (float& x : v) {
        x = dist(rng);
    }
    return v;
}

// Two weight sets: the towers of both frames.
ops::Conv2dConfig towerConv(std::uint32_t in, std::uint32_t out, std::uint32_t h, std::uint32_t w, std::uint32_t k) {
    return ops::Conv2dConfig{.inChannels = in,
                             .inHeight = h,
                             .inWidth = w,
                             .outChannels = out,
                             .kernelH = k,
                             .kernelW = k,
                             .relu = true,
                             .weightSets = 2};
}

// The layers of one scale (both frames' towers at that scale share the ops, not the weights).
struct Scale {
    ops::Conv2dConfig conv1, conv2;
    ops::MaxPool2dConfig pool;
    ops::Conv2dBackward op1, op2;
    ops::MaxPool2d poolOp;
    ops::MaxPool2dBackward poolBack;
    ops::ActivationBackward relu2; // conv1's ReLU's gradient is fused into the pool's
};

struct Tower {
    const Scale* scale = nullptr;
    Tensor x, a1, p1, gp1, ga1;
    Param w1, b1, w2, b2;
    TensorView out, gOut;  // the tower's slice of the concatenation and of its gradient
    std::uint32_t set = 0; // its weights' set in the scale's convolution ops (its frame)
};

class MouthStep {
public:
    static Result<MouthStep> create(DeviceContext& device, const TrainBenchOptions& o);
    void record(Recorder& r, float rate) const;
    const Tensor& loss() const { return loss_; }
    std::uint64_t parameters() const;

private:
    std::vector<std::unique_ptr<Scale>> scales_;
    std::vector<Tower> towers_;
    Tensor concat_, gConcat_, h1_, h2_, y_, gh1_, gh2_, gy_, target_, loss_;
    Param f1w_, f1b_, f2w_, f2b_, f3w_, f3b_;
    std::optional<ops::FullyConnectedBatched> fc1_, fc2_, fc3_;
    std::optional<ops::FullyConnectedBackward> fc1Back_, fc2Back_, fc3Back_;
    std::optional<ops::ActivationBackward> reluH_;
    std::optional<ops::Loss> lossOp_;
    std::optional<ops::Adagrad> adagrad_;
};

Result<MouthStep> MouthStep::create(DeviceContext& device, const TrainBenchOptions& o) {
    MouthStep s;
    const std::uint32_t f = o.filters, n = o.batch;
    std::uint64_t seed = 1;
    VKFACE_ASSIGN(const face::NetworkConfig shapes, face::configByName(o.shapes));
    const std::uint32_t k = shapes.kernel;
    for (auto [h, w] :
         {std::pair{shapes.largeHeight, shapes.largeWidth}, std::pair{shapes.smallHeight, shapes.smallWidth}}) {
        const ops::Conv2dConfig c1 = towerConv(3, f, h, w, k);
        const ops::MaxPool2dConfig pool{.channels = f, .inHeight = c1.outHeight(), .inWidth = c1.outWidth()};
        const ops::Conv2dConfig c2 = towerConv(f, f, pool.outHeight(), pool.outWidth(), k);
        VKFACE_ASSIGN(ops::Conv2dBackward op1,
                      ops::Conv2dBackward::create(device, c1, "conv1", /*inputGradient=*/false));
        VKFACE_ASSIGN(ops::Conv2dBackward op2, ops::Conv2dBackward::create(device, c2, "conv2"));
        VKFACE_ASSIGN(ops::MaxPool2d poolOp, ops::MaxPool2d::create(device, pool, "pool"));
        VKFACE_ASSIGN(ops::MaxPool2dBackward poolBack,
                      ops::MaxPool2dBackward::create(device, pool, "pool", /*reluInput=*/true));
        VKFACE_ASSIGN(ops::ActivationBackward relu2,
                      ops::ActivationBackward::create(device, ops::ActivationKind::Relu,
                                                      static_cast<std::uint32_t>(c2.outputShape(1).perItem()),
                                                      "relu2"));
        s.scales_.push_back(std::make_unique<Scale>(Scale{c1, c2, pool, std::move(op1), std::move(op2),
                                                          std::move(poolOp), std::move(poolBack), std::move(relu2)}));
    }
    std::vector<Shape> towerShapes;
    for (std::size_t t = 0; t < 4; ++t) {
        towerShapes.push_back(s.scales_[t % 2]->conv2.outputShape(n));
    }
    std::uint32_t features = 0;
    for (const Shape& sh : towerShapes) {
        features += static_cast<std::uint32_t>(sh.perItem());
    }
    VKFACE_ASSIGN(s.concat_, Tensor::create(device, {{n, features, 1, 1}}, "concat"));
    VKFACE_ASSIGN(s.gConcat_, Tensor::create(device, {{n, features, 1, 1}}, "concat gradient"));
    const std::vector<TensorView> outs = ops::concatGradients(s.concat_.view(), towerShapes);
    const std::vector<TensorView> gOuts = ops::concatGradients(s.gConcat_.view(), towerShapes);
    for (std::size_t t = 0; t < 4; ++t) {
        const Scale& sc = *s.scales_[t % 2];
        Tower tw;
        tw.scale = &sc;
        tw.set = static_cast<std::uint32_t>(t / 2);
        VKFACE_ASSIGN(tw.x, Tensor::create(device, {sc.conv1.inputShape(n)}, "frame"));
        VKFACE_TRY(tw.x.upload(uniform(sc.conv1.inputShape(n).elements(), 10 + static_cast<std::uint32_t>(t))));
        VKFACE_ASSIGN(tw.a1, Tensor::create(device, {sc.conv1.outputShape(n)}, "conv1"));
        VKFACE_ASSIGN(tw.ga1, Tensor::create(device, {sc.conv1.outputShape(n)}, "conv1 gradient"));
        VKFACE_ASSIGN(tw.p1, Tensor::create(device, {sc.pool.outputShape(n)}, "pool"));
        VKFACE_ASSIGN(tw.gp1, Tensor::create(device, {sc.pool.outputShape(n)}, "pool gradient"));
        const std::uint32_t taps = k * k, fan1 = 3 * taps, fan2 = f * taps;
        VKFACE_ASSIGN(tw.w1,
                      makeParam(device, {f, 3, k, k},
                                ops::initialWeights(ops::WeightInit::He, f * fan1, fan1, f * taps, seed++), "w1"));
        VKFACE_ASSIGN(tw.b1, makeParam(device, {1, f, 1, 1}, std::vector<float>(f, 0.0f), "b1"));
        VKFACE_ASSIGN(tw.w2,
                      makeParam(device, {f, f, k, k},
                                ops::initialWeights(ops::WeightInit::He, f * fan2, fan2, f * taps, seed++), "w2"));
        VKFACE_ASSIGN(tw.b2, makeParam(device, {1, f, 1, 1}, std::vector<float>(f, 0.0f), "b2"));
        tw.out = outs[t];
        tw.gOut = gOuts[t];
        s.towers_.push_back(std::move(tw));
    }
    auto fcParams = [&](Param& w, Param& b, std::uint32_t in, std::uint32_t out, ops::WeightInit init) -> Result<void> {
        VKFACE_ASSIGN(w, makeParam(device, {out, in, 1, 1},
                                   ops::initialWeights(init, std::size_t(out) * in, in, out, seed++), "fc w"));
        VKFACE_ASSIGN(b, makeParam(device, {1, out, 1, 1}, std::vector<float>(out, 0.0f), "fc b"));
        return {};
    };
    VKFACE_TRY(fcParams(s.f1w_, s.f1b_, features, o.hidden, ops::WeightInit::He));
    VKFACE_TRY(fcParams(s.f2w_, s.f2b_, o.hidden, o.hidden, ops::WeightInit::He));
    VKFACE_TRY(fcParams(s.f3w_, s.f3b_, o.hidden, o.outputs, ops::WeightInit::Xavier));
    VKFACE_ASSIGN(s.fc1_, ops::FullyConnectedBatched::create(
                              device, {.inFeatures = features, .outFeatures = o.hidden, .relu = true}, "fc1"));
    VKFACE_ASSIGN(s.fc2_, ops::FullyConnectedBatched::create(
                              device, {.inFeatures = o.hidden, .outFeatures = o.hidden, .relu = true}, "fc2"));
    VKFACE_ASSIGN(
        s.fc3_, ops::FullyConnectedBatched::create(device, {.inFeatures = o.hidden, .outFeatures = o.outputs}, "fc3"));
    VKFACE_ASSIGN(s.fc1Back_, ops::FullyConnectedBackward::create(
                                  device, {.inFeatures = features, .outFeatures = o.hidden}, "fc1"));
    VKFACE_ASSIGN(s.fc2Back_, ops::FullyConnectedBackward::create(
                                  device, {.inFeatures = o.hidden, .outFeatures = o.hidden}, "fc2"));
    VKFACE_ASSIGN(s.fc3Back_, ops::FullyConnectedBackward::create(
                                  device, {.inFeatures = o.hidden, .outFeatures = o.outputs}, "fc3"));
    VKFACE_ASSIGN(s.reluH_, ops::ActivationBackward::create(device, ops::ActivationKind::Relu, o.hidden, "relu fc"));
    VKFACE_ASSIGN(s.lossOp_, ops::Loss::create(device, ops::LossKind::L2, o.outputs, "loss"));
    VKFACE_ASSIGN(s.adagrad_, ops::Adagrad::create(device, ops::kAdagradEpsilon, "adagrad"));
    for (auto [t, sh] : {std::pair{&s.h1_, Shape{n, o.hidden, 1, 1}}, std::pair{&s.h2_, Shape{n, o.hidden, 1, 1}},
                         std::pair{&s.gh1_, Shape{n, o.hidden, 1, 1}}, std::pair{&s.gh2_, Shape{n, o.hidden, 1, 1}},
                         std::pair{&s.y_, Shape{n, o.outputs, 1, 1}}, std::pair{&s.gy_, Shape{n, o.outputs, 1, 1}},
                         std::pair{&s.target_, Shape{n, o.outputs, 1, 1}}, std::pair{&s.loss_, Shape{1, 1, 1, 1}}}) {
        VKFACE_ASSIGN(*t, Tensor::create(device, {sh}, "activations"));
    }
    VKFACE_TRY(s.target_.upload(uniform(std::size_t(n) * o.outputs, 99)));
    return s;
}

void MouthStep::record(Recorder& r, float rate) const {
    for (const auto& sc : scales_) {
        ops::ConvWeights sets1[2], sets2[2];
        for (const Tower& t : towers_) {
            if (t.scale == sc.get()) {
                sets1[t.set] = {t.w1.value.view(), t.b1.value.view()};
                sets2[t.set] = {t.w2.value.view(), t.b2.value.view()};
            }
        }
        sc->op1.recordPack(r, sets1);
        sc->op2.recordPack(r, sets2);
    }
    r.computeBarrier();
    for (const Tower& t : towers_) {
        t.scale->op1.recordForward(r, t.x.view(), t.set, t.a1.view());
    }
    r.computeBarrier();
    for (const Tower& t : towers_) {
        t.scale->poolOp.record(r, t.a1.view(), t.p1.view());
    }
    r.computeBarrier();
    for (const Tower& t : towers_) {
        t.scale->op2.recordForward(r, t.p1.view(), t.set, t.out);
    }
    r.computeBarrier();
    fc1_->record(r, concat_.view(), f1w_.value.view(), f1b_.value.view(), h1_.view());
    r.computeBarrier();
    fc2_->record(r, h1_.view(), f2w_.value.view(), f2b_.value.view(), h2_.view());
    r.computeBarrier();
    fc3_->record(r, h2_.view(), f3w_.value.view(), f3b_.value.view(), y_.view());
    r.computeBarrier();
    lossOp_->record(r, y_.view(), target_.view(), gy_.view(), loss_.view());
    r.computeBarrier();
    fc3Back_->record(r, h2_.view(), gy_.view(), f3w_.value.view(), f3w_.grad.view(), f3b_.grad.view(), gh2_.view());
    r.computeBarrier();
    reluH_->record(r, h2_.view(), gh2_.view(), gh2_.view());
    r.computeBarrier();
    fc2Back_->record(r, h1_.view(), gh2_.view(), f2w_.value.view(), f2w_.grad.view(), f2b_.grad.view(), gh1_.view());
    r.computeBarrier();
    reluH_->record(r, h1_.view(), gh1_.view(), gh1_.view());
    r.computeBarrier();
    fc1Back_->record(r, concat_.view(), gh1_.view(), f1w_.value.view(), f1w_.grad.view(), f1b_.grad.view(),
                     gConcat_.view());
    r.computeBarrier();
    for (const Tower& t : towers_) {
        t.scale->relu2.record(r, t.out, t.gOut, t.gOut);
    }
    r.computeBarrier();
    for (const Tower& t : towers_) {
        t.scale->op2.recordWeightGrad(r, t.p1.view(), t.gOut, t.set, t.w2.grad.view(), t.b2.grad.view());
        t.scale->op2.recordInputGrad(r, t.gOut, t.set, t.gp1.view());
    }
    r.computeBarrier();
    for (const Tower& t : towers_) {
        t.scale->poolBack.record(r, t.a1.view(), t.gp1.view(), t.ga1.view());
    }
    r.computeBarrier();
    for (const Tower& t : towers_) {
        t.scale->op1.recordWeightGrad(r, t.x.view(), t.ga1.view(), t.set, t.w1.grad.view(), t.b1.grad.view());
    }
    r.computeBarrier();
    auto update = [&](const Param& p) { adagrad_->record(r, p.value.view(), p.grad.view(), p.accum.view(), rate); };
    for (const Tower& t : towers_) {
        for (const Param* p : {&t.w1, &t.b1, &t.w2, &t.b2}) {
            update(*p);
        }
    }
    for (const Param* p : {&f1w_, &f1b_, &f2w_, &f2b_, &f3w_, &f3b_}) {
        update(*p);
    }
}

std::uint64_t MouthStep::parameters() const {
    std::uint64_t count = 0;
    for (const Tower& t : towers_) {
        count += t.w1.value.shape().elements() + t.b1.value.shape().elements() + t.w2.value.shape().elements() +
                 t.b2.value.shape().elements();
    }
    for (const Param* p : {&f1w_, &f1b_, &f2w_, &f2b_, &f3w_, &f3b_}) {
        count += p->value.shape().elements();
    }
    return count;
}

double processCpuMs() {
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

// One step with a timestamp around every dispatch: the time per kernel, summed over the dispatches of each
// op and kernel, largest first.
Result<void> printProfile(DeviceContext& device, const MouthStep& step, DescriptorArena& arena) {
    VKFACE_ASSIGN(std::unique_ptr<Profiler> profiler, Profiler::create(device, 512, 1));
    arena.reset();
    Result<void> recorded;
    VKFACE_TRY(device.submitAndWait(
        [&](VkCommandBuffer cmd) {
            Recorder r(device, cmd, arena, profiler.get());
            profiler->begin(cmd, 0);
            step.record(r, 0.01f);
            recorded = r.finish();
        },
        "a profiled training step"));
    VKFACE_TRY(recorded);
    VKFACE_ASSIGN(const bool collected, profiler->collect(0));
    if (!collected) {
        return makeError("the profiled step's timestamps are not available");
    }
    fmt::print("{}", stepProfileTable(*profiler));
    return {};
}

Result<void> runTrainBench(const GlobalOptions& global, const TrainBenchOptions& o) {
    std::unique_ptr<DeviceContext> device = openDevice(global);
    if (!device) {
        return makeError("no device");
    }
    VKFACE_ASSIGN(MouthStep step, MouthStep::create(*device, o));
    VKFACE_ASSIGN(DescriptorArena arena, DescriptorArena::create(*device, "train-bench"));
    // One step: its wall time and the process's CPU time (all the driver's threads) in ms, and the loss of the
    // forward it ran. On a shared machine the CPU time is closer to the work done than the wall time is.
    struct StepTime {
        double wallMs = 0, cpuMs = 0;
        float loss = 0;
    };
    auto runStep = [&](float rate) -> Result<StepTime> {
        arena.reset();
        Result<void> recorded;
        const double cpuStart = processCpuMs();
        const auto start = std::chrono::steady_clock::now();
        VKFACE_TRY(device->submitAndWait(
            [&](VkCommandBuffer cmd) {
                Recorder r(*device, cmd, arena);
                step.record(r, rate);
                recorded = r.finish();
            },
            "a training step"));
        const auto end = std::chrono::steady_clock::now();
        VKFACE_TRY(recorded);
        VKFACE_ASSIGN(std::vector<float> value, step.loss().download());
        return StepTime{std::chrono::duration<double, std::milli>(end - start).count(), processCpuMs() - cpuStart,
                        value[0]};
    };
    // The check: with a tiny learning rate, the loss of the repeated batch falls from one step to the next.
    // AdaGrad's first step moves every weight by the rate against its gradient's sign, a descent direction, but
    // one that changes a unit of a 37632-input layer by about rate * 37632 * |x|: 1e-6 keeps that small. It
    // also warms up.
    std::vector<float> losses;
    for (int i = 0; i < 2; ++i) {
        VKFACE_ASSIGN(const auto result, runStep(1e-6f));
        losses.push_back(result.loss);
        if (!std::isfinite(result.loss) || (i > 0 && !(losses[i] < losses[i - 1]))) {
            return makeError(fmt::format("the loss of a repeated batch did not fall ({} -> {}): the step is wrong",
                                         losses.front(), result.loss));
        }
    }
    std::vector<double> ms, cpuMs;
    for (int i = 0; i < o.steps; ++i) {
        VKFACE_ASSIGN(const auto result, runStep(0.01f));
        ms.push_back(result.wallMs);
        cpuMs.push_back(result.cpuMs);
    }
    std::sort(cpuMs.begin(), cpuMs.end());
    std::vector<double> sorted = ms;
    std::sort(sorted.begin(), sorted.end());
    fmt::print("device: {}\n", device->describe());
    fmt::print("mouth network, {} shapes, filters {}, hidden {}, outputs {}, batch {}: {:.1f} M parameters\n", o.shapes,
               o.filters, o.hidden, o.outputs, o.batch, step.parameters() / 1e6);
    fmt::print("training step (forward, L2 loss, backward, AdaGrad): median {:.1f} ms (min {:.1f}, max {:.1f}) over {} "
               "steps, process CPU time median {:.1f} ms (checked first: the loss of a repeated batch fell {:.4f} -> "
               "{:.4f})\n",
               sorted[sorted.size() / 2], sorted.front(), sorted.back(), sorted.size(), cpuMs[cpuMs.size() / 2],
               losses.front(), losses.back());
    if (o.profile) {
        VKFACE_TRY(printProfile(*device, step, arena));
    }
    return {};
}

void setupTrainBench(CLI::App& cmd, GlobalOptions& global) {
    auto o = std::make_shared<TrainBenchOptions>();
    cmd.description("Time one training step of the mouth network's shape (batch 64) with the engine's training ops");
    cmd.add_option("--filters", o->filters, "Filters of both convolutions")->check(CLI::Range(1, 256));
    cmd.add_option("--hidden", o->hidden, "Width of the two hidden fully connected layers")->check(CLI::Range(1, 4096));
    cmd.add_option("--outputs", o->outputs, "Network outputs")->check(CLI::Range(1, 1024));
    cmd.add_option("--batch", o->batch, "Mini-batch size")->check(CLI::Range(1, 1024));
    cmd.add_option("--steps", o->steps, "Timed steps (the median is reported)")->check(CLI::Range(1, 1000));
    cmd.add_flag("--profile", o->profile, "Also time each kernel of one step (timestamps)");
    cmd.add_option("--shapes", o->shapes, "Input sizes and kernel of this configuration's towers")
        ->check(CLI::IsMember({"paper", "small", "shipped"}))
        ->capture_default_str();
    cmd.callback([o, &global] {
        if (Result<void> r = runTrainBench(global, *o); !r) {
            fail(r.error().message);
        }
    });
}

} // namespace

VKFACE_COMMAND(train_bench, setupTrainBench);

} // namespace vkface::tools
