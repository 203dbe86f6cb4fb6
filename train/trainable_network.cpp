#include "train/trainable_network.hpp"

#include "engine/ops/concat_backward.hpp"
#include "engine/ops/elementwise.hpp"

#include <fmt/format.h>

namespace vkface::train {

ParamBuffer::ParamBuffer(const Buffer* buffer, std::uint64_t offset, Shape shape)
    : buffer_(buffer)
    , offset_(offset)
    , shape_(shape) {}

Result<void> ParamBuffer::upload(DeviceContext& device, std::span<const float> values) const {
    VKFACE_CHECK(values.size() == shape_.elements());
    return uploadBytes(device, *buffer_, offset_ * 4, std::as_bytes(values));
}

Result<std::vector<float>> ParamBuffer::download(DeviceContext& device) const {
    std::vector<float> values(shape_.elements());
    VKFACE_TRY(downloadBytes(device, *buffer_, offset_ * 4, std::as_writable_bytes(std::span(values))));
    return values;
}

TensorView ParamBuffer::view() const {
    return TensorView{.buffer = buffer_->handle(),
                      .bufferBytes = buffer_->allocatedSize(),
                      .offset = static_cast<std::uint32_t>(offset_),
                      .batchStride = static_cast<std::uint32_t>(shape_.perItem()),
                      .shape = shape_};
}

namespace {

// The layers of one scale: both frames' towers at that scale share the ops, not the weights.
struct ScaleOps {
    std::vector<ops::Conv2dConfig> convs; // conv1, conv2, conv3 (as many as the tower has)
    ops::MaxPool2dConfig pool;
    std::vector<ops::Conv2dBackward> conv;
    std::vector<ops::ActivationBackward> relu; // of conv2 on (conv1's ReLU is fused into the pool's gradient)
    std::optional<ops::MaxPool2d> poolOp;
    std::optional<ops::MaxPool2dBackward> poolBack;
    // A rest network's difference, frame t - rest reference: rest * -1, then + frame t.
    std::optional<ops::Elementwise> restNegate, restAdd;
};

struct Tower {
    const ScaleOps* scale = nullptr;
    Tensor x;
    // A rest network's second pair: x is the rest reference, diff (what its convolution reads) frame t - x, with
    // frame t the input of tower `frameTower`.
    std::optional<Tensor> diff, negated;
    std::size_t frameTower = 0;
    TensorView input() const { return diff ? diff->view() : x.view(); }
    // Per convolution: its (ReLU'd) output and that output's gradient; the last convolution's are the tower's
    // slices of the concatenation, unless the tower is one convolution (then the pool's are).
    std::vector<Tensor> own;
    std::vector<TensorView> a, ga;
    TensorView p, gp; // the pool's output and its gradient
    std::vector<const Parameter*> w, b;
    std::uint32_t set = 0; // its weights' set in its scale's convolution ops
};

} // namespace

struct TrainableNetwork::Impl {
    std::vector<std::unique_ptr<ScaleOps>> scales;
    std::vector<Tower> towers;
    Tensor concat, gConcat, h1, h2, gh1, gh2, gy;
    const Parameter* fcw[3] = {};
    const Parameter* fcb[3] = {};
    std::optional<ops::FullyConnectedBatched> fc[3];
    std::optional<ops::FullyConnectedBackward> fcBack[3];
    std::optional<ops::ActivationBackward> reluHidden;
    std::optional<ops::ActivationBackward> reluFeatures; // the last convolutions' ReLU, over the concatenation
    std::optional<ops::Loss> loss;
    std::optional<ops::Adagrad> adagrad;
};

TrainableNetwork::~TrainableNetwork() = default;

ops::LossKind TrainableNetwork::lossKind() const {
    return kind_ == face::NetworkKind::Neutral ? ops::LossKind::Logistic : ops::LossKind::L2;
}

const Tensor* TrainableNetwork::restDifference(std::size_t i) const {
    const auto& diff = impl_->towers.at(i).diff;
    return diff ? &*diff : nullptr;
}

std::size_t TrainableNetwork::inputCount() const {
    return impl_->towers.size();
}

const Tensor& TrainableNetwork::input(std::size_t i) const {
    return impl_->towers[i].x;
}

Tensor& TrainableNetwork::input(std::size_t i) {
    return impl_->towers[i].x;
}

namespace {

Result<const graph::TensorData*> initializer(const graph::Graph& g, const std::string& name, std::uint64_t elements) {
    auto it = g.initializers.find(name);
    if (it == g.initializers.end() || it->second.isInteger || it->second.values.size() != elements) {
        return makeError(
            fmt::format("the model '{}' has no initializer '{}' of {} values, as its configuration says it "
                        "should: is it a vkface network (face::buildNetwork)?",
                        g.name, name, elements));
    }
    return &it->second;
}

// `sets`: the towers of these shapes (one per frame), each with its own weights.
ops::Conv2dConfig convConfig(const face::NetworkConfig& c, std::uint32_t in, std::uint32_t out, std::uint32_t h,
                             std::uint32_t w, std::uint32_t sets) {
    return ops::Conv2dConfig{.inChannels = in,
                             .inHeight = h,
                             .inWidth = w,
                             .outChannels = out,
                             .kernelH = c.kernel,
                             .kernelW = c.kernel,
                             .relu = true,
                             .weightSets = sets};
}

} // namespace

Result<std::unique_ptr<TrainableNetwork>> TrainableNetwork::create(DeviceContext& device, const graph::Graph& graph,
                                                                   std::uint32_t batch) {
    std::unique_ptr<TrainableNetwork> net(new TrainableNetwork());
    net->device_ = &device;
    net->graph_ = graph;
    net->batch_ = batch;
    VKFACE_ASSIGN(net->kind_, face::networkKind(graph));
    VKFACE_ASSIGN(net->config_, face::networkConfig(graph));
    const face::NetworkConfig& c = net->config_;
    if (c.sharedTowers) {
        return makeError("training a network whose towers share weights (shared_towers) is not supported: train it "
                         "with separate towers");
    }
    net->outputs_ = face::outputCount(net->kind_);
    net->impl_ = std::make_unique<Impl>();
    Impl& m = *net->impl_;
    const std::uint32_t n = batch, channels = face::inputChannels(net->kind_);

    // Parameters get their ranges as they are met; the buffers are made and filled once all are known.
    std::vector<std::pair<Parameter*, const graph::TensorData*>> initial;
    auto param = [&](const std::string& name, Shape shape) -> Result<const Parameter*> {
        VKFACE_ASSIGN(const graph::TensorData* init, initializer(graph, name, shape.elements()));
        Parameter& p = net->params_[name];
        p.name = name;
        p.value = ParamBuffer(&net->values_, net->paramFloats_, shape);
        p.grad = ParamBuffer(&net->grads_, net->paramFloats_, shape);
        p.accum = ParamBuffer(&net->accums_, net->paramFloats_, shape);
        net->paramFloats_ += (shape.elements() + 15) / 16 * 16;
        initial.emplace_back(&p, init);
        return &p;
    };

    const std::uint32_t frames = face::framePairs(net->kind_, c);
    const bool rest = face::usesRest(net->kind_, c);
    for (bool large : {true, false}) {
        auto s = std::make_unique<ScaleOps>();
        std::uint32_t h = large ? c.largeHeight : c.smallHeight, w = large ? c.largeWidth : c.smallWidth;
        std::uint32_t in = channels;
        for (std::uint32_t layer = 1; layer <= c.convLayers; ++layer) {
            const std::uint32_t filters = layer == 1 ? c.conv1Filters : c.conv2Filters;
            const ops::Conv2dConfig conv = convConfig(c, in, filters, h, w, frames);
            const std::string name = fmt::format("conv{}", layer);
            VKFACE_ASSIGN(ops::Conv2dBackward op,
                          ops::Conv2dBackward::create(device, conv, name, /*inputGradient=*/layer > 1));
            if (layer > 1) {
                VKFACE_ASSIGN(ops::ActivationBackward relu,
                              ops::ActivationBackward::create(device, ops::ActivationKind::Relu,
                                                              static_cast<std::uint32_t>(conv.outputShape(1).perItem()),
                                                              name + " relu"));
                s->relu.push_back(std::move(relu));
            }
            s->convs.push_back(conv);
            s->conv.push_back(std::move(op));
            h = conv.outHeight();
            w = conv.outWidth();
            if (layer == 1) {
                s->pool = ops::MaxPool2dConfig{.channels = filters,
                                               .inHeight = h,
                                               .inWidth = w,
                                               .kernelH = c.pool,
                                               .kernelW = c.pool,
                                               .strideH = c.pool,
                                               .strideW = c.pool};
                VKFACE_ASSIGN(s->poolOp, ops::MaxPool2d::create(device, s->pool, "pool"));
                VKFACE_ASSIGN(s->poolBack, ops::MaxPool2dBackward::create(device, s->pool, "pool", /*reluInput=*/true));
                h = s->pool.outHeight();
                w = s->pool.outWidth();
            }
            in = filters;
        }
        m.scales.push_back(std::move(s));
    }
    if (graph.inputs.size() != 2 * frames) {
        return makeError(fmt::format("the model '{}' has {} inputs where its configuration gives {}", graph.name,
                                     graph.inputs.size(), 2 * frames));
    }
    auto towerOutput = [&](const ScaleOps& s) {
        return c.convLayers == 1 ? s.pool.outputShape(n) : s.convs.back().outputShape(n);
    };
    std::vector<Shape> towerShapes;
    std::uint32_t features = 0;
    for (std::uint32_t t = 0; t < 2 * frames; ++t) {
        towerShapes.push_back(towerOutput(*m.scales[t % 2]));
        features += static_cast<std::uint32_t>(towerShapes.back().perItem());
    }
    VKFACE_ASSIGN(m.concat, Tensor::create(device, {{n, features, 1, 1}}, "features"));
    VKFACE_ASSIGN(m.gConcat, Tensor::create(device, {{n, features, 1, 1}}, "features gradient"));
    const std::vector<TensorView> outs = ops::concatGradients(m.concat.view(), towerShapes);
    const std::vector<TensorView> gOuts = ops::concatGradients(m.gConcat.view(), towerShapes);
    for (std::uint32_t t = 0; t < 2 * frames; ++t) {
        ScaleOps& s = *m.scales[t % 2];
        const bool large = t % 2 == 0;
        const bool difference = rest && t >= 2;
        const std::string in = difference ? face::restInput(large) : face::frameInput(t >= 2, large);
        // Parameters are named by what the tower reads: rest_diff.* for a rest network's second pair.
        const std::string towerName = difference ? face::restDifference(large) : in;
        if (graph.inputs[t].name != in) {
            return makeError(fmt::format("the model '{}' has input '{}' where a vkface network has '{}'", graph.name,
                                         graph.inputs[t].name, in));
        }
        Tower tw;
        tw.scale = &s;
        tw.set = t / 2;
        VKFACE_ASSIGN(tw.x, Tensor::create(device, {s.convs[0].inputShape(n)}, in));
        if (difference) {
            VKFACE_ASSIGN(tw.diff, Tensor::create(device, {s.convs[0].inputShape(n)}, towerName));
            VKFACE_ASSIGN(tw.negated, Tensor::create(device, {s.convs[0].inputShape(n)}, in + ".negated"));
            tw.frameTower = t - 2;
            const std::uint32_t perItem = static_cast<std::uint32_t>(s.convs[0].inputShape(1).perItem());
            VKFACE_ASSIGN(s.restNegate, ops::Elementwise::create(device, ops::BinaryOp::Mul, ops::Broadcast::Scalar,
                                                                 perItem, towerName + " negate"));
            const float minusOne[] = {-1.0f};
            VKFACE_TRY(s.restNegate->uploadConstant(minusOne));
            VKFACE_ASSIGN(s.restAdd, ops::Elementwise::create(device, ops::BinaryOp::Add, ops::Broadcast::Same, perItem,
                                                              towerName));
        }
        for (std::uint32_t layer = 1; layer <= c.convLayers; ++layer) {
            const ops::Conv2dConfig& conv = s.convs[layer - 1];
            const std::string prefix = fmt::format("{}.conv{}", towerName, layer);
            VKFACE_ASSIGN(const Parameter* w,
                          param(prefix + ".weight", {conv.outChannels, conv.inChannels, conv.kernelH, conv.kernelW}));
            VKFACE_ASSIGN(const Parameter* b, param(prefix + ".bias", {1, conv.outChannels, 1, 1}));
            tw.w.push_back(w);
            tw.b.push_back(b);
            if (layer == c.convLayers && layer > 1) {
                tw.a.push_back(outs[t]);
                tw.ga.push_back(gOuts[t]);
                continue;
            }
            for (int grad = 0; grad < 2; ++grad) {
                VKFACE_ASSIGN(Tensor own, Tensor::create(device, {conv.outputShape(n)}, prefix));
                (grad ? tw.ga : tw.a).push_back(own.view());
                tw.own.push_back(std::move(own));
            }
        }
        if (c.convLayers == 1) {
            tw.p = outs[t];
            tw.gp = gOuts[t];
        } else {
            for (int grad = 0; grad < 2; ++grad) {
                VKFACE_ASSIGN(Tensor own, Tensor::create(device, {s.pool.outputShape(n)}, in + ".pool"));
                (grad ? tw.gp : tw.p) = own.view();
                tw.own.push_back(std::move(own));
            }
        }
        m.towers.push_back(std::move(tw));
    }

    const std::uint32_t widths[] = {features, c.hidden, c.hidden};
    const std::uint32_t outsOf[] = {c.hidden, c.hidden, net->outputs_};
    for (int i = 0; i < 3; ++i) {
        const std::string name = fmt::format("fc{}", i + 1);
        VKFACE_ASSIGN(m.fcw[i], param(name + ".weight", {outsOf[i], widths[i], 1, 1}));
        VKFACE_ASSIGN(m.fcb[i], param(name + ".bias", {1, outsOf[i], 1, 1}));
        VKFACE_ASSIGN(m.fc[i], ops::FullyConnectedBatched::create(
                                   device, {.inFeatures = widths[i], .outFeatures = outsOf[i], .relu = i < 2}, name));
        VKFACE_ASSIGN(m.fcBack[i], ops::FullyConnectedBackward::create(
                                       device, {.inFeatures = widths[i], .outFeatures = outsOf[i]}, name));
    }
    // A rest network's one constant (the -1 of its difference) is not a parameter.
    const std::size_t constants = rest ? 1 : 0;
    if (net->params_.size() + constants != graph.initializers.size()) {
        return makeError(fmt::format("the model '{}' has {} initializers where its configuration gives {}", graph.name,
                                     graph.initializers.size(), net->params_.size() + constants));
    }
    if (net->paramFloats_ > UINT32_MAX) {
        return makeError(fmt::format("the model '{}' has {} parameters, more than a training view can address; train "
                                     "a smaller configuration",
                                     graph.name, net->paramFloats_));
    }
    std::vector<float> values(net->paramFloats_, 0.0f);
    for (auto [p, init] : initial) {
        std::copy(init->values.begin(), init->values.end(), values.begin() + p->value.view().offset);
    }
    for (auto [buffer, name] : {std::pair{&net->values_, "parameters"}, std::pair{&net->grads_, "gradients"},
                                std::pair{&net->accums_, "accumulators"}}) {
        VKFACE_ASSIGN(*buffer, Buffer::create(device, net->paramFloats_ * 4, kStorageUsage, MemoryUse::Device, name));
    }
    VKFACE_TRY(uploadBytes(device, net->values_, 0, std::as_bytes(std::span(values))));
    // The gaps' gradients stay zero, so that the update leaves the gaps as they are.
    std::fill(values.begin(), values.end(), 0.0f);
    VKFACE_TRY(uploadBytes(device, net->grads_, 0, std::as_bytes(std::span(values))));
    VKFACE_TRY(uploadBytes(device, net->accums_, 0, std::as_bytes(std::span(values))));
    VKFACE_ASSIGN(m.reluHidden,
                  ops::ActivationBackward::create(device, ops::ActivationKind::Relu, c.hidden, "fc relu"));
    if (c.convLayers > 1) {
        VKFACE_ASSIGN(m.reluFeatures,
                      ops::ActivationBackward::create(device, ops::ActivationKind::Relu, features, "features relu"));
    }
    VKFACE_ASSIGN(m.loss, ops::Loss::create(device, net->lossKind(), net->outputs_, "loss"));
    VKFACE_ASSIGN(m.adagrad, ops::Adagrad::create(device, ops::kAdagradEpsilon, "adagrad"));
    const Shape hidden{n, c.hidden, 1, 1}, out{n, net->outputs_, 1, 1};
    for (auto [t, sh, name] :
         {std::tuple{&m.h1, hidden, "fc1"}, std::tuple{&m.h2, hidden, "fc2"},
          std::tuple{&m.gh1, hidden, "fc1 gradient"}, std::tuple{&m.gh2, hidden, "fc2 gradient"},
          std::tuple{&m.gy, out, "output gradient"}, std::tuple{&net->y_, out, "output"},
          std::tuple{&net->target_, out, "target"}, std::tuple{&net->loss_, Shape{1, 1, 1, 1}, "loss"}}) {
        VKFACE_ASSIGN(*t, Tensor::create(device, {sh}, name));
    }
    return net;
}

void TrainableNetwork::recordForward(Recorder& r) const {
    const Impl& m = *impl_;
    // The convolutions read their weights packed: refreshed from the parameters at every forward, so that
    // whatever changed them (the optimizer, an upload) is what the step sees.
    for (const auto& s : m.scales) {
        for (std::size_t l = 0; l < s->conv.size(); ++l) {
            std::vector<ops::ConvWeights> sets(s->convs[l].weightSets);
            for (const Tower& t : m.towers) {
                if (t.scale == s.get()) {
                    sets[t.set] = {t.w[l]->value.view(), t.b[l]->value.view()};
                }
            }
            s->conv[l].recordPack(r, sets);
        }
    }
    // A rest network's difference towers read frame t - rest: the negation, then the sum.
    bool differences = false;
    for (const Tower& t : m.towers) {
        if (t.diff) {
            t.scale->restNegate->record(r, t.x.view(), t.negated->view());
            differences = true;
        }
    }
    if (differences) {
        r.computeBarrier();
        for (const Tower& t : m.towers) {
            if (t.diff) {
                t.scale->restAdd->record(r, m.towers[t.frameTower].x.view(), t.negated->view(), t.diff->view());
            }
        }
    }
    r.computeBarrier();
    for (const Tower& t : m.towers) {
        t.scale->conv[0].recordForward(r, t.input(), t.set, t.a[0]);
    }
    r.computeBarrier();
    for (const Tower& t : m.towers) {
        t.scale->poolOp->record(r, t.a[0], t.p);
    }
    r.computeBarrier();
    for (std::size_t l = 1; l < config_.convLayers; ++l) {
        for (const Tower& t : m.towers) {
            t.scale->conv[l].recordForward(r, l == 1 ? t.p : t.a[l - 1], t.set, t.a[l]);
        }
        r.computeBarrier();
    }
    const TensorView in[] = {m.concat.view(), m.h1.view(), m.h2.view()};
    const TensorView out[] = {m.h1.view(), m.h2.view(), y_.view()};
    for (int i = 0; i < 3; ++i) {
        m.fc[i]->record(r, in[i], m.fcw[i]->value.view(), m.fcb[i]->value.view(), out[i]);
        r.computeBarrier();
    }
}

void TrainableNetwork::recordBackward(Recorder& r) const {
    const Impl& m = *impl_;
    m.loss->record(r, y_.view(), target_.view(), m.gy.view(), loss_.view());
    r.computeBarrier();
    const TensorView in[] = {m.concat.view(), m.h1.view(), m.h2.view()};
    const TensorView gOut[] = {m.gh1.view(), m.gh2.view(), m.gy.view()};
    const TensorView gIn[] = {m.gConcat.view(), m.gh1.view(), m.gh2.view()};
    for (int i = 2; i >= 0; --i) {
        m.fcBack[i]->record(r, in[i], gOut[i], m.fcw[i]->value.view(), m.fcw[i]->grad.view(), m.fcb[i]->grad.view(),
                            gIn[i]);
        r.computeBarrier();
        if (i > 0) {
            m.reluHidden->record(r, in[i], gIn[i], gIn[i]);
            r.computeBarrier();
        }
    }
    for (std::size_t l = config_.convLayers; l-- > 1;) {
        if (l + 1 == config_.convLayers) {
            // The last convolutions' ReLU'd outputs are the concatenation, all of it: one pass over its gradient.
            m.reluFeatures->record(r, m.concat.view(), m.gConcat.view(), m.gConcat.view());
        } else {
            for (const Tower& t : m.towers) {
                t.scale->relu[l - 1].record(r, t.a[l], t.ga[l], t.ga[l]);
            }
        }
        r.computeBarrier();
        for (const Tower& t : m.towers) {
            const TensorView& x = l == 1 ? t.p : t.a[l - 1];
            const TensorView& gx = l == 1 ? t.gp : t.ga[l - 1];
            t.scale->conv[l].recordWeightGrad(r, x, t.ga[l], t.set, t.w[l]->grad.view(), t.b[l]->grad.view());
            t.scale->conv[l].recordInputGrad(r, t.ga[l], t.set, gx);
        }
        r.computeBarrier();
    }
    // The pool's gradient, with conv1's ReLU's.
    for (const Tower& t : m.towers) {
        t.scale->poolBack->record(r, t.a[0], t.gp, t.ga[0]);
    }
    r.computeBarrier();
    for (const Tower& t : m.towers) {
        t.scale->conv[0].recordWeightGrad(r, t.input(), t.ga[0], t.set, t.w[0]->grad.view(), t.b[0]->grad.view());
    }
    r.computeBarrier();
}

void TrainableNetwork::recordUpdate(Recorder& r, float rate) const {
    auto all = [&](const Buffer& b) {
        return TensorView{.buffer = b.handle(),
                          .bufferBytes = b.allocatedSize(),
                          .batchStride = static_cast<std::uint32_t>(paramFloats_),
                          .shape = Shape{1, static_cast<std::uint32_t>(paramFloats_), 1, 1}};
    };
    impl_->adagrad->record(r, all(values_), all(grads_), all(accums_), rate);
    r.computeBarrier();
}

std::uint64_t TrainableNetwork::parameterCount() const {
    std::uint64_t count = 0;
    for (const auto& [name, p] : params_) {
        count += p.value.shape().elements();
    }
    return count;
}

Result<graph::Graph> TrainableNetwork::exportGraph() const {
    graph::Graph g = graph_;
    for (const auto& [name, p] : params_) {
        VKFACE_ASSIGN(g.initializers.at(name).values, p.value.download(*device_));
    }
    return g;
}

Result<std::vector<float>> TrainableNetwork::accumulators() const {
    std::vector<float> all;
    all.reserve(parameterCount());
    for (const auto& [name, p] : params_) {
        VKFACE_ASSIGN(const std::vector<float> values, p.accum.download(*device_));
        all.insert(all.end(), values.begin(), values.end());
    }
    return all;
}

Result<void> TrainableNetwork::setAccumulators(std::span<const float> values) const {
    if (values.size() != parameterCount()) {
        return makeError(fmt::format("optimizer state of {} values for a network of {} parameters", values.size(),
                                     parameterCount()));
    }
    std::size_t at = 0;
    for (const auto& [name, p] : params_) {
        const std::size_t count = p.accum.shape().elements();
        VKFACE_TRY(p.accum.upload(*device_, values.subspan(at, count)));
        at += count;
    }
    return {};
}

} // namespace vkface::train
