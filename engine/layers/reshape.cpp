// Flatten, Reshape, Identity and Dropout nodes: views of their input's storage, no steps.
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
    if (n.op == "Identity" || n.op == "Dropout") {
        if (n.outputs.size() > 1 && b.uses(n.outputs[1])) {
            return nodeError(n, "the dropout mask output is not supported");
        }
        VKFACE_ASSIGN(int in, b.valueOf(n, 0));
        return b.alias(n, in, b.value(in).dims);
    }
    VKFACE_ASSIGN(int in, b.valueOf(n, 0));
    const Dims& d = b.value(in).dims;
    Dims out;
    if (n.op == "Flatten") {
        VKFACE_ASSIGN(std::int64_t axis, n.getInt("axis", 1));
        if (axis < 0) {
            axis += static_cast<std::int64_t>(d.size());
        }
        if (axis != 1) {
            return nodeError(n, fmt::format("axis={} would mix the batch into the features; only axis=1 is "
                                            "supported",
                                            axis));
        }
        out = {d[0], static_cast<std::int64_t>(product(d, 1))};
    } else {
        const graph::TensorData* shape = n.inputs.size() > 1 ? b.initializer(n.inputs[1]) : nullptr;
        if (!shape || !shape->isInteger || shape->dims.size() != 1) {
            return nodeError(n, "the target shape must be a constant 1-D integer tensor");
        }
        VKFACE_ASSIGN(std::int64_t allowZero, n.getInt("allowzero", 0));
        if (allowZero) {
            return nodeError(n, "allowzero=1 is not supported");
        }
        int infer = -1;
        std::uint64_t known = 1;
        const std::uint64_t total = product(d);
        for (std::size_t i = 0; i < shape->ints.size(); ++i) {
            std::int64_t v = shape->ints[i];
            if (v == 0) {
                if (i >= d.size()) {
                    return nodeError(n, "a 0 in the target shape refers past the input's dimensions");
                }
                v = d[i];
            }
            if (v == -1) {
                if (infer >= 0) {
                    return nodeError(n, "more than one -1 in the target shape");
                }
                infer = static_cast<int>(i);
            } else if (v <= 0) {
                return nodeError(n, fmt::format("target dimension {} is invalid", v));
            } else if (known > total / static_cast<std::uint64_t>(v)) {
                // Checked before multiplying: huge sizes could wrap the product into a plausible count.
                return nodeError(n, fmt::format("cannot reshape {} to {}", dimsText(d), dimsText(shape->ints)));
            } else {
                known *= static_cast<std::uint64_t>(v);
            }
            out.push_back(v);
        }
        if (infer >= 0) {
            if (known == 0 || total % known) {
                return nodeError(n, fmt::format("cannot reshape {} to {}", dimsText(d), dimsText(shape->ints)));
            }
            out[infer] = static_cast<std::int64_t>(total / known);
        }
        if (out.empty() || product(out) != total || out[0] != d[0]) {
            return nodeError(n, fmt::format("reshaping {} to {} must keep the batch as the first dimension",
                                            dimsText(d), dimsText(out)));
        }
    }
    return b.alias(n, in, out);
}

} // namespace

const OpKind& opKind_reshape() {
    static const OpKind kind{
        .name = "reshape", .onnxOps = {"Flatten", "Reshape", "Identity", "Dropout"}, .lower = lower};
    return kind;
}

} // namespace vkface::layers
