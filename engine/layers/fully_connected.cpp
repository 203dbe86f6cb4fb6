// Gemm nodes and MatMul nodes (with a following Add of a constant vector, and a Relu, folded in) as
// fully_connected steps. Their weights are uploaded as [out][in] after folding transB, alpha and the input's
// feature order (Step::inputOrder); the bias scaled by beta.
#include "engine/ops/fully_connected.hpp"
#include "engine/network_plan.hpp"
#include "engine/plan_builder.hpp"

#include <fmt/format.h>

namespace vkface::layers {

namespace {

using plan::Step;
using plan::detail::Builder;
using plan::detail::dimsText;
using plan::detail::nodeError;

struct FullyConnectedStep {
    std::uint32_t inFeatures = 0, outFeatures = 0;
    bool relu = false;
    bool transposeWeights = false; // the initializer is [in][out]
    float weightScale = 1.0f, biasScale = 1.0f;
};

Result<void> lowerGemm(Builder& b, const graph::Node& n) {
    VKFACE_ASSIGN(int in, b.valueOf(n, 0));
    const plan::Value& x = b.value(in);
    VKFACE_ASSIGN(std::int64_t transA, n.getInt("transA", 0));
    VKFACE_ASSIGN(std::int64_t transB, n.getInt("transB", 0));
    VKFACE_ASSIGN(float alpha, n.getFloat("alpha", 1.0f));
    VKFACE_ASSIGN(float beta, n.getFloat("beta", 1.0f));
    if (transA != 0) {
        return nodeError(n, "transA=1 is not supported (the first input is the batch of row vectors)");
    }
    if (x.dims.size() != 2) {
        return nodeError(
            n, fmt::format("the input must be 2-D [batch, features], not {}; add a Flatten", dimsText(x.dims)));
    }
    const graph::TensorData* w = n.inputs.size() > 1 ? b.initializer(n.inputs[1]) : nullptr;
    if (!w || w->isInteger || w->dims.size() != 2) {
        return nodeError(n, "the second input must be a constant 2-D weight matrix");
    }
    const std::int64_t k = transB ? w->dims[1] : w->dims[0];
    const std::int64_t o = transB ? w->dims[0] : w->dims[1];
    if (k != x.dims[1]) {
        return nodeError(n, fmt::format("weights {} (transB={}) do not fit {} input features", dimsText(w->dims),
                                        transB, x.dims[1]));
    }
    Step s;
    s.kind = &opKind("fully_connected");
    s.name = n.name;
    s.inputs = {in};
    FullyConnectedStep fc{.inFeatures = static_cast<std::uint32_t>(k),
                          .outFeatures = static_cast<std::uint32_t>(o),
                          .transposeWeights = transB == 0,
                          .weightScale = alpha};
    s.weights = n.inputs[1];
    s.inputOrder = b.featureOrder(in);
    if (n.inputs.size() > 2 && !n.inputs[2].empty()) {
        const graph::TensorData* c = b.initializer(n.inputs[2]);
        if (!c || c->isInteger || (c->elements() != static_cast<std::uint64_t>(o) && c->elements() != 1)) {
            return nodeError(n, "the bias (C) must be a constant of one value per output, or one value");
        }
        s.bias = n.inputs[2];
        fc.biasScale = beta;
    }
    std::string outName = n.outputs[0];
    fc.relu = b.fuseRelu(n.outputs[0], s, outName);
    VKFACE_ASSIGN(s.output, b.addValue(outName, {b.batch(), o}, -1, 0));
    b.name(n.outputs[0], s.output);
    s.params = fc;
    b.pushStep(std::move(s));
    b.lowered(n);
    return {};
}

Result<void> lowerMatMul(Builder& b, const graph::Node& n) {
    VKFACE_ASSIGN(int in, b.valueOf(n, 0));
    const plan::Value& x = b.value(in);
    const graph::TensorData* w = n.inputs.size() > 1 ? b.initializer(n.inputs[1]) : nullptr;
    if (!w || w->isInteger || w->dims.size() != 2 || x.dims.size() != 2 || w->dims[0] != x.dims[1]) {
        return nodeError(n, "only [batch, K] x constant [K, N] products are supported");
    }
    Step s;
    s.kind = &opKind("fully_connected");
    s.name = n.name;
    s.inputs = {in};
    FullyConnectedStep fc{.inFeatures = static_cast<std::uint32_t>(w->dims[0]),
                          .outFeatures = static_cast<std::uint32_t>(w->dims[1]),
                          .transposeWeights = true};
    s.weights = n.inputs[1];
    s.inputOrder = b.featureOrder(in);
    std::string outName = n.outputs[0];
    // MatMul + Add of a constant vector is a Gemm with a bias.
    if (const graph::Node* add = b.soleConsumer(n.outputs[0]); add && add->op == "Add" && add->inputs.size() == 2) {
        const std::string& other = add->inputs[0] == n.outputs[0] ? add->inputs[1] : add->inputs[0];
        const graph::TensorData* bias = b.initializer(other);
        if (bias && !bias->isInteger && bias->elements() == fc.outFeatures) {
            s.bias = other;
            s.fused = add->name;
            b.fuse(*add);
            outName = add->outputs[0];
        }
    }
    const std::string beforeRelu = outName;
    fc.relu = b.fuseRelu(outName, s, outName);
    VKFACE_ASSIGN(s.output, b.addValue(outName, {b.batch(), fc.outFeatures}, -1, 0));
    b.name(n.outputs[0], s.output);
    b.name(beforeRelu, s.output);
    s.params = fc;
    b.pushStep(std::move(s));
    b.lowered(n);
    return {};
}

Result<void> lower(Builder& b, const graph::Node& n) {
    return n.op == "Gemm" ? lowerGemm(b, n) : lowerMatMul(b, n);
}

class FullyConnectedLayer final : public NetworkLayer {
public:
    FullyConnectedLayer(ops::FullyConnected op, bool tuned)
        : op_(std::move(op))
        , tuned_(tuned) {}
    void record(Recorder& recorder, const StepViews& views) const override {
        op_.record(recorder, views.inputs[0], views.output);
    }
    StepCost cost(const plan::Plan& plan, const Step&) const override {
        return {fmt::format("fully_connected ({})", precisionInfo(op_.config().precision).name), op_.flops(plan.batch),
                op_.weightBytes()};
    }
    std::optional<TunableLayer> tunable(const plan::Plan& plan, const Step&) const override {
        return TunableLayer{std::string(), op_.config(), 1, plan.batch};
    }
    bool tuned() const override { return tuned_; }

private:
    ops::FullyConnected op_;
    bool tuned_;
};

Result<std::unique_ptr<NetworkLayer>> instantiate(const LayerContext& context, const Step& step) {
    const FullyConnectedStep& fc = step.as<FullyConnectedStep>();
    const ops::FullyConnectedConfig c{.inFeatures = fc.inFeatures,
                                      .outFeatures = fc.outFeatures,
                                      .relu = fc.relu,
                                      .precision = context.precision,
                                      .maxBatch = context.plan.batch};
    const std::optional<ops::FullyConnectedTiling> tuned =
        context.tunings ? context.tunings->fullyConnected(c) : std::nullopt;
    VKFACE_ASSIGN(ops::FullyConnected op, tuned ? ops::FullyConnected::create(context.device, c, *tuned, context.name)
                                                : ops::FullyConnected::create(context.device, c, context.name));
    const std::vector<float>& src = context.constant(step.weights);
    std::vector<float> w(std::size_t(c.inFeatures) * c.outFeatures);
    // Column s of the layer's weights multiplies stored input feature s: the graph's feature inputOrder[s].
    VKFACE_CHECK(step.inputOrder.empty() || step.inputOrder.size() == c.inFeatures);
    for (std::uint32_t o = 0; o < c.outFeatures; ++o) {
        for (std::uint32_t s = 0; s < c.inFeatures; ++s) {
            const std::uint32_t k = step.inputOrder.empty() ? s : step.inputOrder[s];
            const float v =
                fc.transposeWeights ? src[std::size_t(k) * c.outFeatures + o] : src[std::size_t(o) * c.inFeatures + k];
            w[std::size_t(o) * c.inFeatures + s] = v * fc.weightScale;
        }
    }
    std::vector<float> b;
    if (!step.bias.empty()) {
        const std::vector<float>& bv = context.constant(step.bias);
        b.resize(c.outFeatures);
        for (std::uint32_t o = 0; o < c.outFeatures; ++o) {
            b[o] = (bv.size() == 1 ? bv[0] : bv[o]) * fc.biasScale;
        }
    }
    VKFACE_TRY(op.upload(w, b));
    return std::unique_ptr<NetworkLayer>(std::make_unique<FullyConnectedLayer>(std::move(op), tuned.has_value()));
}

} // namespace

const OpKind& opKind_fully_connected() {
    static const OpKind kind{.name = "fully_connected",
                             .onnxOps = {"Gemm", "MatMul"},
                             .lower = lower,
                             .instantiate = instantiate,
                             .anyInputOrder = true};
    return kind;
}

} // namespace vkface::layers
