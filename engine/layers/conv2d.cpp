// Conv nodes (with a following Relu and MaxPool folded in where they can be) as conv2d steps, whose
// params are an ops::Conv2dConfig; convolutions of the same shapes on independent inputs share a dispatch.
#include "engine/ops/conv2d.hpp"
#include "engine/network_plan.hpp"
#include "engine/plan_builder.hpp"

#include <fmt/format.h>

namespace vkface::layers {

namespace {

using plan::Step;
using plan::detail::Builder;
using plan::detail::Dims;
using plan::detail::dimsText;
using plan::detail::nodeError;
using plan::detail::readWindow;
using plan::detail::Window;

// Folds a following MaxPool into the convolution when the pool is the tensor's only reader and its windows tile
// the output: window = stride, no padding or dilation, and floor mode (or sizes that divide).
Result<void> fusePool(Builder& b, const std::string& tensor, Step& step, ops::Conv2dConfig& c,
                      std::string& outputName) {
    const graph::Node* next = b.soleConsumer(tensor);
    if (!next || next->op != "MaxPool" || next->outputs.size() != 1) {
        return {};
    }
    VKFACE_ASSIGN(Dims kernel, next->getInts("kernel_shape", {}));
    VKFACE_ASSIGN(std::int64_t order, next->getInt("storage_order", 0));
    VKFACE_ASSIGN(std::int64_t ceilMode, next->getInt("ceil_mode", 0));
    Result<Window> win = readWindow(*next, c.outHeight(), c.outWidth(), kernel);
    if (!win || order != 0) {
        return {}; // lowered on its own, which reports what is wrong
    }
    const Window& w = *win;
    const bool tiles = w.kh == w.sh && w.kw == w.sw && w.dh == 1 && w.dw == 1 && w.pt + w.pl + w.pb + w.pr == 0;
    const bool exact = c.outHeight() % w.kh == 0 && c.outWidth() % w.kw == 0;
    // Wider windows would need wider column blocks per invocation than the kernel's registers hold.
    if (!tiles || (ceilMode != 0 && !exact) || w.kh > c.outHeight() || w.kw > c.outWidth() || w.kw > 8) {
        return {};
    }
    c.poolH = w.kh, c.poolW = w.kw;
    step.fused += (step.fused.empty() ? "" : ",") + next->name;
    b.fuse(*next);
    outputName = next->outputs[0];
    return {};
}

Result<void> lower(Builder& b, const graph::Node& n) {
    VKFACE_ASSIGN(int in, b.valueOf(n, 0));
    const plan::Value& x = b.value(in);
    const graph::TensorData* w = n.inputs.size() > 1 ? b.initializer(n.inputs[1]) : nullptr;
    if (!w || w->isInteger || w->dims.size() != 4) {
        return nodeError(n, "the weights must be a constant 4-D tensor [out, in, kh, kw]");
    }
    if (x.dims.size() != 4) {
        return nodeError(n, fmt::format("the input must be 4-D (NCHW), not {}", dimsText(x.dims)));
    }
    VKFACE_ASSIGN(std::int64_t group, n.getInt("group", 1));
    if (group != 1) {
        return nodeError(n, fmt::format("group={} (grouped or depthwise convolution) is not supported", group));
    }
    if (w->dims[1] != x.dims[1]) {
        return nodeError(n, fmt::format("weights {} do not fit an input of {} channels", dimsText(w->dims), x.dims[1]));
    }
    VKFACE_ASSIGN(Dims kernel, n.getInts("kernel_shape", {w->dims[2], w->dims[3]}));
    if (kernel.size() != 2 || kernel[0] != w->dims[2] || kernel[1] != w->dims[3]) {
        return nodeError(n, "kernel_shape does not match the weights");
    }
    VKFACE_ASSIGN(Window win, readWindow(n, x.shape.h, x.shape.w, kernel));
    Step s;
    s.kind = &opKind("conv2d");
    s.name = n.name;
    s.inputs = {in};
    s.weights = n.inputs[1];
    if (n.inputs.size() > 2 && !n.inputs[2].empty()) {
        const graph::TensorData* bias = b.initializer(n.inputs[2]);
        if (!bias || bias->isInteger || bias->elements() != static_cast<std::uint64_t>(w->dims[0])) {
            return nodeError(n, "the bias must be a constant of one value per output channel");
        }
        s.bias = n.inputs[2];
    }
    ops::Conv2dConfig c{.inChannels = x.shape.c,
                        .inHeight = x.shape.h,
                        .inWidth = x.shape.w,
                        .outChannels = static_cast<std::uint32_t>(w->dims[0]),
                        .kernelH = win.kh,
                        .kernelW = win.kw,
                        .strideH = win.sh,
                        .strideW = win.sw,
                        .padTop = win.pt,
                        .padLeft = win.pl,
                        .padBottom = win.pb,
                        .padRight = win.pr,
                        .dilationH = win.dh,
                        .dilationW = win.dw};
    if (Result<void> valid = ops::validate(c); !valid) {
        return nodeError(n, valid.error().message);
    }
    std::string outName = n.outputs[0];
    c.relu = b.fuseRelu(n.outputs[0], s, outName);
    VKFACE_TRY(fusePool(b, outName, s, c, outName));
    VKFACE_ASSIGN(s.output, b.addValue(outName, {b.batch(), c.outChannels, c.resultHeight(), c.resultWidth()}, -1, 0));
    if (outName != n.outputs[0] && !c.pooled()) {
        b.name(n.outputs[0], s.output); // nothing else reads the pre-ReLU tensor
    }
    s.params = c;
    b.pushStep(std::move(s));
    b.lowered(n);
    return {};
}

bool shareDispatch(const Step& lead, const Step& other) {
    return other.as<ops::Conv2dConfig>() == lead.as<ops::Conv2dConfig>() && other.bias.empty() == lead.bias.empty();
}

std::uint32_t instancesOf(const Step& step) {
    return static_cast<std::uint32_t>(step.siblings.size() + 1);
}

class Conv2dLayer final : public NetworkLayer {
public:
    explicit Conv2dLayer(ops::Conv2d op, bool tuned)
        : op_(std::move(op))
        , tuned_(tuned) {}

    void record(Recorder& recorder, const StepViews& views) const override {
        if (views.members.empty()) {
            op_.record(recorder, views.inputs[0], views.output);
            return;
        }
        std::vector<ops::Conv2d::Instance> instances;
        for (const StepViews::Member& m : views.members) {
            instances.push_back({m.input, m.output, m.weightSet});
        }
        op_.record(recorder, instances);
    }
    StepCost cost(const plan::Plan& plan, const Step& step) const override {
        return {"conv2d", op_.flops(plan.batch) * instancesOf(step), op_.weightBytes()};
    }
    std::optional<TunableLayer> tunable(const plan::Plan& plan, const Step& step) const override {
        return TunableLayer{std::string(), op_.config(), instancesOf(step), plan.batch};
    }
    bool tuned() const override { return tuned_; }

private:
    ops::Conv2d op_;
    bool tuned_;
};

Result<std::unique_ptr<NetworkLayer>> instantiate(const LayerContext& context, const Step& step) {
    ops::Conv2dConfig conv = step.as<ops::Conv2dConfig>();
    conv.weightSets = step.weightSets();
    // fp16 storage under int8 too (NetworkOptions::precision).
    conv.precision = context.precision == Precision::Fp32 ? Precision::Fp32 : Precision::Fp16;
    const std::optional<ops::Conv2dTiling> tuned =
        context.tunings ? context.tunings->conv2d(conv, instancesOf(step), context.plan.batch) : std::nullopt;
    VKFACE_ASSIGN(ops::Conv2d op, tuned ? ops::Conv2d::create(context.device, conv, *tuned, context.name)
                                        : ops::Conv2d::create(context.device, conv, context.name));
    // The weight sets in order: the step's, then each sibling's that is not a repeat.
    std::vector<float> weights, bias;
    std::uint32_t sets = 0;
    auto add = [&](const Step& member) {
        if (member.weightSet < sets) {
            return;
        }
        VKFACE_CHECK(member.weightSet == sets);
        ++sets;
        const std::vector<float>& w = context.constant(member.weights);
        weights.insert(weights.end(), w.begin(), w.end());
        if (!member.bias.empty()) {
            const std::vector<float>& b = context.constant(member.bias);
            bias.insert(bias.end(), b.begin(), b.end());
        }
    };
    add(step);
    for (const Step& sib : step.siblings) {
        add(sib);
    }
    VKFACE_TRY(op.upload(weights, bias));
    return std::unique_ptr<NetworkLayer>(std::make_unique<Conv2dLayer>(std::move(op), tuned.has_value()));
}

} // namespace

const OpKind& opKind_conv2d() {
    static const OpKind kind{.name = "conv2d",
                             .onnxOps = {"Conv"},
                             .lower = lower,
                             .instantiate = instantiate,
                             .maxInstances = ops::kConv2dMaxInstances,
                             .shareDispatch = shareDispatch};
    return kind;
}

} // namespace vkface::layers
