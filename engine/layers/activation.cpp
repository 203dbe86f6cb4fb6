// Relu and Sigmoid nodes that no earlier step took in, as activation steps (params: an ops::ActivationKind),
// in place where nothing else reads their input.
#include "engine/ops/activation.hpp"
#include "engine/network_plan.hpp"
#include "engine/plan_builder.hpp"

namespace vkface::layers {

namespace {

using plan::Step;

Result<void> lower(plan::detail::Builder& b, const graph::Node& n) {
    VKFACE_ASSIGN(int in, b.valueOf(n, 0));
    Step s;
    s.kind = &opKind("activation");
    s.name = n.name;
    s.params = n.op == "Relu" ? ops::ActivationKind::Relu : ops::ActivationKind::Sigmoid;
    s.inputs = {in};
    // In place when nothing else reads the input and it is not a graph input.
    const bool inPlace = b.soleConsumer(n.inputs[0]) == &n && b.root(b.value(in).root).kind == plan::RootKind::Arena;
    VKFACE_ASSIGN(s.output, b.addValue(n.outputs[0], b.value(in).dims, inPlace ? b.value(in).root : -1,
                                       inPlace ? b.value(in).itemOffset : 0));
    b.pushStep(std::move(s));
    b.lowered(n);
    return {};
}

class ActivationLayer final : public NetworkLayer {
public:
    explicit ActivationLayer(ops::Activation op)
        : op_(std::move(op)) {}
    void record(Recorder& recorder, const StepViews& views) const override {
        op_.record(recorder, views.inputs[0], views.output);
    }
    StepCost cost(const plan::Plan& plan, const Step& step) const override {
        return {std::string(ops::activationName(op_.kind())), plan.values[step.inputs[0]].shape.elements(), 0};
    }

private:
    ops::Activation op_;
};

Result<std::unique_ptr<NetworkLayer>> instantiate(const LayerContext& context, const Step& step) {
    const std::uint32_t perItem = static_cast<std::uint32_t>(context.plan.values[step.inputs[0]].shape.perItem());
    VKFACE_ASSIGN(ops::Activation op,
                  ops::Activation::create(context.device, step.as<ops::ActivationKind>(), perItem, context.name));
    return std::unique_ptr<NetworkLayer>(std::make_unique<ActivationLayer>(std::move(op)));
}

} // namespace

const OpKind& opKind_activation() {
    static const OpKind kind{
        .name = "activation", .onnxOps = {"Relu", "Sigmoid"}, .lower = lower, .instantiate = instantiate};
    return kind;
}

} // namespace vkface::layers
