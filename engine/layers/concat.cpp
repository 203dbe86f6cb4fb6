// Concat nodes along the feature or channel axis. Each input whose storage the output's can take in is written
// in place by its producer; the others are copied (concat steps, an ops::Concat each, which also copy graph
// outputs that cannot be bound in place: plan_storage.cpp).
#include "engine/ops/concat.hpp"
#include "engine/network_plan.hpp"
#include "engine/plan_builder.hpp"

#include <algorithm>
#include <fmt/format.h>

namespace vkface::layers {

namespace {

using plan::detail::Dims;
using plan::detail::dimsText;
using plan::detail::nodeError;
using plan::detail::product;

Result<void> lower(plan::detail::Builder& b, const graph::Node& n) {
    if (n.inputs.empty()) {
        return nodeError(n, "has no inputs");
    }
    VKFACE_ASSIGN(std::int64_t axis, n.getInt("axis", 1));
    VKFACE_ASSIGN(int first, b.valueOf(n, 0));
    const Dims base = b.value(first).dims;
    if (axis < 0) {
        axis += static_cast<std::int64_t>(base.size());
    }
    if (axis != 1) {
        return nodeError(n, fmt::format("concatenation along axis {} is not supported (only the feature or "
                                        "channel axis, 1)",
                                        axis));
    }
    std::vector<int> inputs;
    Dims out = base;
    out[1] = 0;
    for (std::size_t i = 0; i < n.inputs.size(); ++i) {
        VKFACE_ASSIGN(int v, b.valueOf(n, i));
        const Dims& d = b.value(v).dims;
        if (d.size() != base.size() || !std::equal(d.begin() + 2, d.end(), base.begin() + 2) || d[0] != base[0]) {
            return nodeError(n, fmt::format("input {} has shape {}, which does not line up with {}", i, dimsText(d),
                                            dimsText(base)));
        }
        out[1] += d[1];
        inputs.push_back(v);
    }
    VKFACE_ASSIGN(int result, b.addValue(n.outputs[0], out, -1, 0));
    const int root = b.value(result).root;

    // The inputs' places: the graph's order, or, where a fully connected layer alone reads the result (and can
    // take its weights' columns in any order), inputs of equal shapes side by side, each group where its first
    // member is. The towers of frame t and t-k at one scale share a dispatch that binds the span of their
    // outputs: side by side, that span holds nothing else, and the other scale's layer needs no barrier after it.
    std::vector<std::size_t> place(inputs.size());
    for (std::size_t i = 0; i < inputs.size(); ++i) {
        place[i] = i;
    }
    const graph::Node* reader = b.soleConsumer(n.outputs[0]);
    const OpKind* readerKind = reader ? opKindForOnnx(reader->op) : nullptr;
    if (readerKind && readerKind->anyInputOrder && reader->inputs[0] == n.outputs[0]) {
        std::vector<std::size_t> order;
        std::vector<bool> taken(inputs.size(), false);
        for (std::size_t i = 0; i < inputs.size(); ++i) {
            if (taken[i]) {
                continue;
            }
            for (std::size_t j = i; j < inputs.size(); ++j) {
                if (!taken[j] && b.value(inputs[j]).dims == b.value(inputs[i]).dims) {
                    taken[j] = true;
                    order.push_back(j);
                }
            }
        }
        place = std::move(order);
    }
    std::vector<std::uint32_t> graphBegin(inputs.size(), 0);
    for (std::size_t i = 1; i < inputs.size(); ++i) {
        graphBegin[i] = graphBegin[i - 1] + static_cast<std::uint32_t>(b.value(inputs[i - 1]).shape.perItem());
    }
    std::vector<std::uint32_t> stored;
    for (std::size_t slot = 0; slot < place.size(); ++slot) {
        const std::uint32_t width = static_cast<std::uint32_t>(b.value(inputs[place[slot]]).shape.perItem());
        for (std::uint32_t f = 0; f < width; ++f) {
            stored.push_back(graphBegin[place[slot]] + f);
        }
    }
    if (!std::is_sorted(stored.begin(), stored.end())) {
        b.setFeatureOrder(result, stored);
    }

    std::uint32_t begin = 0;
    for (std::size_t slot = 0; slot < place.size(); ++slot) {
        const std::size_t i = place[slot];
        const int v = inputs[i];
        const plan::Value& x = b.value(v);
        const std::uint32_t width = static_cast<std::uint32_t>(x.shape.perItem());
        const int from = x.root;
        // In place when the input's storage is an arena root it fills exactly: its producer (and any op that
        // works in place after it) writes into the slice, and its other readers read the slice. A graph input,
        // a tensor that is itself a slice, or one that appears twice is copied.
        const bool inPlace = from != root && b.root(from).kind == plan::RootKind::Arena && x.itemOffset == 0 &&
                             b.root(from).perItem == width;
        if (inPlace) {
            for (plan::Value& other : b.values()) {
                if (other.root == from) {
                    other.root = root;
                    other.itemOffset += begin;
                }
            }
            b.root(from).merged = true;
        } else {
            plan::Step copy;
            copy.kind = &opKind("concat");
            copy.name = fmt::format("{}/{}", n.name, i);
            copy.inputs = {v};
            VKFACE_ASSIGN(copy.output, b.addValue(fmt::format("{}/slice{}", n.outputs[0], i), x.dims, root, begin));
            b.pushStep(std::move(copy));
        }
        begin += width;
    }
    b.name(n.outputs[0], result);
    b.lowered(n);
    return {};
}

class ConcatLayer final : public NetworkLayer {
public:
    explicit ConcatLayer(ops::Concat op)
        : op_(std::move(op)) {}
    void record(Recorder& recorder, const StepViews& views) const override {
        op_.record(recorder, views.inputs[0], views.output);
    }
    StepCost cost(const plan::Plan&, const plan::Step&) const override { return {"concat (copy)", 0, 0}; }

private:
    ops::Concat op_;
};

Result<std::unique_ptr<NetworkLayer>> instantiate(const LayerContext& context, const plan::Step&) {
    VKFACE_ASSIGN(ops::Concat op, ops::Concat::create(context.device, context.name));
    return std::unique_ptr<NetworkLayer>(std::make_unique<ConcatLayer>(std::move(op)));
}

} // namespace

const OpKind& opKind_concat() {
    static const OpKind kind{.name = "concat", .onnxOps = {"Concat"}, .lower = lower, .instantiate = instantiate};
    return kind;
}

} // namespace vkface::layers
