// Add and Mul nodes (that no fully connected layer took in as its bias) as elementwise steps: a computed
// tensor with another of its shape or one value per batch item, or with a constant that broadcasts over it.
#include "engine/ops/elementwise.hpp"
#include "engine/network_plan.hpp"
#include "engine/plan_builder.hpp"

#include <algorithm>
#include <fmt/format.h>

namespace vkface::layers {

namespace {

using plan::Step;
using plan::detail::Dims;
using plan::detail::dimsText;
using plan::detail::nodeError;

struct ElementwiseStep {
    ops::BinaryOp op = ops::BinaryOp::Add;
    ops::Broadcast broadcast = ops::Broadcast::Same;
    std::string constant; // the constant operand's initializer; empty: the step's second input
};

// Numpy-style: does constant `c` broadcast over one item of `dims` (batch first) exactly, with only
// leading ones added?
bool broadcastsOverItem(const Dims& c, const Dims& dims) {
    Dims trimmed = c;
    while (!trimmed.empty() && trimmed.front() == 1 && trimmed.size() > dims.size() - 1) {
        trimmed.erase(trimmed.begin());
    }
    while (trimmed.size() < dims.size() - 1) {
        trimmed.insert(trimmed.begin(), 1);
    }
    return std::equal(trimmed.begin(), trimmed.end(), dims.begin() + 1);
}

Result<void> lower(plan::detail::Builder& b, const graph::Node& n) {
    if (n.inputs.size() != 2) {
        return nodeError(n, "needs two inputs");
    }
    Step s;
    s.kind = &opKind("elementwise");
    s.name = n.name;
    ElementwiseStep e{.op = n.op == "Add" ? ops::BinaryOp::Add : ops::BinaryOp::Mul};
    const bool firstConst = b.initializer(n.inputs[0]) != nullptr;
    const bool secondConst = b.initializer(n.inputs[1]) != nullptr;
    if (firstConst && secondConst) {
        return nodeError(n, "both operands are constants (fold them before export)");
    }
    int a = -1;
    if (firstConst || secondConst) {
        // Add and Mul commute: the computed tensor is operand a, the constant operand b.
        const std::string& constName = firstConst ? n.inputs[0] : n.inputs[1];
        VKFACE_ASSIGN(a, b.valueOf(n, firstConst ? 1 : 0));
        const graph::TensorData* c = b.initializer(constName);
        if (c->isInteger) {
            return nodeError(n, "an integer constant operand is not supported");
        }
        if (c->elements() == 1) {
            e.broadcast = ops::Broadcast::Scalar;
        } else if (broadcastsOverItem(c->dims, b.value(a).dims)) {
            e.broadcast = ops::Broadcast::PerItem;
        } else {
            return nodeError(n, fmt::format("broadcasting a constant of shape {} over {} is not supported",
                                            dimsText(c->dims), dimsText(b.value(a).dims)));
        }
        e.constant = constName;
        s.inputs = {a};
    } else {
        VKFACE_ASSIGN(int x, b.valueOf(n, 0));
        VKFACE_ASSIGN(int y, b.valueOf(n, 1));
        if (b.value(x).dims == b.value(y).dims) {
            e.broadcast = ops::Broadcast::Same;
        } else if (b.value(y).shape.perItem() == 1 && b.value(y).shape.n == b.value(x).shape.n) {
            e.broadcast = ops::Broadcast::PerBatch;
        } else if (b.value(x).shape.perItem() == 1 && b.value(y).shape.n == b.value(x).shape.n) {
            e.broadcast = ops::Broadcast::PerBatch;
            std::swap(x, y);
        } else {
            return nodeError(n, fmt::format("broadcasting {} with {} is not supported", dimsText(b.value(x).dims),
                                            dimsText(b.value(y).dims)));
        }
        a = x;
        s.inputs = {x, y};
    }
    const std::string& aName = b.value(a).name;
    const bool inPlace = b.soleConsumer(aName) == &n && b.root(b.value(a).root).kind == plan::RootKind::Arena &&
                         (s.inputs.size() == 1 || b.value(s.inputs[1]).root != b.value(a).root);
    VKFACE_ASSIGN(s.output, b.addValue(n.outputs[0], b.value(a).dims, inPlace ? b.value(a).root : -1,
                                       inPlace ? b.value(a).itemOffset : 0));
    s.params = std::move(e);
    b.pushStep(std::move(s));
    b.lowered(n);
    return {};
}

class ElementwiseLayer final : public NetworkLayer {
public:
    explicit ElementwiseLayer(ops::Elementwise op)
        : op_(std::move(op)) {}
    void record(Recorder& recorder, const StepViews& views) const override {
        if (views.inputs.size() == 1) {
            op_.record(recorder, views.inputs[0], views.output);
        } else {
            op_.record(recorder, views.inputs[0], views.inputs[1], views.output);
        }
    }
    StepCost cost(const plan::Plan& plan, const Step& step) const override {
        return {"elementwise", plan.values[step.inputs[0]].shape.elements(), 0};
    }

private:
    ops::Elementwise op_;
};

Result<std::unique_ptr<NetworkLayer>> instantiate(const LayerContext& context, const Step& step) {
    const ElementwiseStep& e = step.as<ElementwiseStep>();
    const std::uint32_t perItem = static_cast<std::uint32_t>(context.plan.values[step.inputs[0]].shape.perItem());
    VKFACE_ASSIGN(ops::Elementwise op,
                  ops::Elementwise::create(context.device, e.op, e.broadcast, perItem, context.name));
    if (!e.constant.empty()) {
        VKFACE_TRY(op.uploadConstant(context.constant(e.constant)));
    }
    return std::unique_ptr<NetworkLayer>(std::make_unique<ElementwiseLayer>(std::move(op)));
}

} // namespace

const OpKind& opKind_elementwise() {
    static const OpKind kind{
        .name = "elementwise", .onnxOps = {"Add", "Mul"}, .lower = lower, .instantiate = instantiate};
    return kind;
}

} // namespace vkface::layers
