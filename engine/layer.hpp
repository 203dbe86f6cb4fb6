// The op registry: one OpKind per kind of network step, which the planner, the network and its reports consult
// and nothing else dispatches on. An op kind lives in engine/layers/<name>.cpp (its lowering from ONNX nodes to
// plan steps, and the NetworkLayer that creates its device op, uploads its weights and records it) and is
// registered by one line in engine/layers/registry.cpp.
#pragma once

#include "engine/graph.hpp"
#include "engine/recorder.hpp"
#include "engine/tuning.hpp"

#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace vkface {

namespace plan {
struct Step;
struct Plan;
namespace detail {
class Builder;
}
} // namespace plan

// The views a step's dispatch reads and writes, as recorded.
struct StepViews {
    std::vector<TensorView> inputs;
    TensorView output;
    // A step with siblings (plan::Step::siblings): each member's input, output and weight set, the step's first.
    struct Member {
        TensorView input, output;
        std::uint32_t weightSet = 0;
    };
    std::vector<Member> members;
};

// What profiles and `vkface model` report of a step.
struct StepCost {
    std::string kernel;
    std::uint64_t flops = 0;
    std::uint64_t weightBytes = 0;
};

// One step of a network, instantiated on a device: created (pipelines) and uploaded (weights) by
// OpKind::instantiate, recorded any number of times.
class NetworkLayer {
public:
    virtual ~NetworkLayer() = default;
    virtual void record(Recorder& recorder, const StepViews& views) const = 0;
    virtual StepCost cost(const plan::Plan& plan, const plan::Step& step) const = 0;
    // The shapes it runs at, for tuning (convolutions and fully connected layers); none for the others.
    virtual std::optional<TunableLayer> tunable(const plan::Plan&, const plan::Step&) const { return std::nullopt; }
    // Whether it runs with a tiling from NetworkOptions::tunings.
    virtual bool tuned() const { return false; }
};

// What instantiating a step may read.
struct LayerContext {
    DeviceContext& device;
    const graph::Graph& graph;
    const plan::Plan& plan;
    Precision precision = Precision::Fp32;
    const Tunings* tunings = nullptr;
    std::string name; // the step's debug name, with NetworkOptions::kernelPrefix
    // An initializer's values; the plan only names initializers that exist.
    const std::vector<float>& constant(const std::string& initializer) const;
};

struct OpKind {
    std::string_view name;                 // of its steps, as reports and tests see them ("conv2d")
    std::vector<std::string_view> onnxOps; // the ONNX ops whose nodes it lowers
    // Lowers one node (fusing what follows it where it can) into steps, or into views of existing storage.
    Result<void> (*lower)(plan::detail::Builder& builder, const graph::Node& node) = nullptr;
    // The device op of one of its steps; null for kinds that lower to views only.
    Result<std::unique_ptr<NetworkLayer>> (*instantiate)(const LayerContext& context, const plan::Step& step) = nullptr;
    // Steps that one dispatch can hold (plan::Step::siblings), and whether two steps can share one (their shapes
    // and options equal); 1: never merged.
    std::uint32_t maxInstances = 1;
    bool (*shareDispatch)(const plan::Step& lead, const plan::Step& other) = nullptr;
    // Its steps take their input's features in any order (plan::Step::inputOrder), so a concatenation they alone
    // read may place its inputs as suits the dispatches that write it.
    bool anyInputOrder = false;
};

// Every registered kind, and the one that lowers an ONNX op (null for none) or has a name (which must exist).
std::span<const OpKind* const> opKinds();
const OpKind* opKindForOnnx(std::string_view onnxOp);
const OpKind& opKind(std::string_view name);
// The ONNX ops some kind lowers, for error messages.
std::string supportedOnnxOps();

} // namespace vkface
