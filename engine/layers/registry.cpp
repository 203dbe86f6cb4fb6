#include "engine/layer.hpp"

#include "engine/network_plan.hpp"

#include <array>

// Every op kind, one line each: engine/layers/<name>.cpp defines opKind_<name>().
#define VKFACE_OP_KINDS(X)                                                                                             \
    X(conv2d)                                                                                                          \
    X(maxpool2d)                                                                                                       \
    X(fully_connected)                                                                                                 \
    X(activation)                                                                                                      \
    X(elementwise)                                                                                                     \
    X(concat)                                                                                                          \
    X(reshape)

namespace vkface {

namespace layers {
#define VKFACE_DECLARE_KIND(name) const OpKind& opKind_##name();
VKFACE_OP_KINDS(VKFACE_DECLARE_KIND)
#undef VKFACE_DECLARE_KIND
} // namespace layers

std::span<const OpKind* const> opKinds() {
#define VKFACE_LIST_KIND(name) &layers::opKind_##name(),
    static const std::array kinds{VKFACE_OP_KINDS(VKFACE_LIST_KIND)};
#undef VKFACE_LIST_KIND
    return kinds;
}

const OpKind* opKindForOnnx(std::string_view onnxOp) {
    for (const OpKind* kind : opKinds()) {
        for (std::string_view op : kind->onnxOps) {
            if (op == onnxOp) {
                return kind;
            }
        }
    }
    return nullptr;
}

const OpKind& opKind(std::string_view name) {
    for (const OpKind* kind : opKinds()) {
        if (kind->name == name) {
            return *kind;
        }
    }
    VKFACE_CHECK_MSG(false, "no op kind of that name is registered");
    return *opKinds().front();
}

std::string supportedOnnxOps() {
    std::string out;
    for (const OpKind* kind : opKinds()) {
        for (std::string_view op : kind->onnxOps) {
            out += (out.empty() ? "" : ", ") + std::string(op);
        }
    }
    return out;
}

const std::vector<float>& LayerContext::constant(const std::string& initializer) const {
    auto it = graph.initializers.find(initializer);
    VKFACE_CHECK(it != graph.initializers.end());
    return it->second.values;
}

} // namespace vkface
