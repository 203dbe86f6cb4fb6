// MaxPool nodes that no convolution took in (engine/layers/conv2d.cpp) as maxpool2d steps; params: an
// ops::MaxPool2dConfig.
#include "engine/ops/maxpool2d.hpp"
#include "engine/network_plan.hpp"
#include "engine/plan_builder.hpp"

#include <fmt/format.h>

namespace vkface::layers {

namespace {

using plan::Step;
using plan::detail::Builder;
using plan::detail::Dims;
using plan::detail::nodeError;

Result<void> lower(Builder& b, const graph::Node& n) {
    VKFACE_ASSIGN(int in, b.valueOf(n, 0));
    const plan::Value& x = b.value(in);
    if (x.dims.size() != 4) {
        return nodeError(n, fmt::format("the input must be 4-D (NCHW), not {}", plan::detail::dimsText(x.dims)));
    }
    if (n.outputs.size() > 1) {
        return nodeError(n, "the Indices output is not supported");
    }
    VKFACE_ASSIGN(std::int64_t order, n.getInt("storage_order", 0));
    VKFACE_ASSIGN(std::int64_t ceilMode, n.getInt("ceil_mode", 0));
    if (order != 0) {
        return nodeError(n, "storage_order=1 is not supported");
    }
    VKFACE_ASSIGN(Dims kernel, n.getInts("kernel_shape", {}));
    VKFACE_ASSIGN(plan::detail::Window win, plan::detail::readWindow(n, x.shape.h, x.shape.w, kernel));
    Step s;
    s.kind = &opKind("maxpool2d");
    s.name = n.name;
    s.inputs = {in};
    const ops::MaxPool2dConfig c{.channels = x.shape.c,
                                 .inHeight = x.shape.h,
                                 .inWidth = x.shape.w,
                                 .kernelH = win.kh,
                                 .kernelW = win.kw,
                                 .strideH = win.sh,
                                 .strideW = win.sw,
                                 .padTop = win.pt,
                                 .padLeft = win.pl,
                                 .padBottom = win.pb,
                                 .padRight = win.pr,
                                 .dilationH = win.dh,
                                 .dilationW = win.dw,
                                 .ceilMode = ceilMode != 0};
    if (Result<void> valid = ops::validate(c); !valid) {
        return nodeError(n, valid.error().message);
    }
    VKFACE_ASSIGN(s.output, b.addValue(n.outputs[0], {b.batch(), c.channels, c.outHeight(), c.outWidth()}, -1, 0));
    s.params = c;
    b.pushStep(std::move(s));
    b.lowered(n);
    return {};
}

class MaxPool2dLayer final : public NetworkLayer {
public:
    explicit MaxPool2dLayer(ops::MaxPool2d op)
        : op_(std::move(op)) {}
    void record(Recorder& recorder, const StepViews& views) const override {
        op_.record(recorder, views.inputs[0], views.output);
    }
    StepCost cost(const plan::Plan& plan, const Step& step) const override {
        return {"maxpool2d", plan.values[step.output].shape.elements() * op_.config().kernelH * op_.config().kernelW,
                0};
    }

private:
    ops::MaxPool2d op_;
};

Result<std::unique_ptr<NetworkLayer>> instantiate(const LayerContext& context, const Step& step) {
    VKFACE_ASSIGN(ops::MaxPool2d op,
                  ops::MaxPool2d::create(context.device, step.as<ops::MaxPool2dConfig>(), context.name));
    return std::unique_ptr<NetworkLayer>(std::make_unique<MaxPool2dLayer>(std::move(op)));
}

} // namespace

const OpKind& opKind_maxpool2d() {
    static const OpKind kind{.name = "maxpool2d", .onnxOps = {"MaxPool"}, .lower = lower, .instantiate = instantiate};
    return kind;
}

} // namespace vkface::layers
