// A Graph compiled for a device: one op per step of its plan (network_plan.hpp), weights uploaded in the
// layouts the kernels want, intermediates in one arena buffer reused by lifetime. It is recorded into a
// command buffer once and run many times; the whole network is one submission.
//
// Inputs and outputs are the network's own tensors (the inputs side by side in one buffer, so that sibling
// convolutions of two inputs share a dispatch) unless record() is given bindings, which make the
// network read from and write into views the caller owns (a ring of preprocessed frames, a slice of the
// renderer's weight buffer). Recording begins with a barrier, so work recorded before it (preprocessing)
// is visible; work recorded after it must add its own barrier before reading the outputs.
//
// Runs of one Network must not overlap: they share the arena.
#pragma once

#include "engine/graph.hpp"
#include "engine/layer.hpp"
#include "engine/network_plan.hpp"
#include "engine/recorded_commands.hpp"
#include "engine/tuning.hpp"

#include <memory>
#include <span>

namespace vkface {

struct NetworkOptions {
    std::uint32_t batch = 1;
    // Weight storage: fully connected layers take it as is; convolutions store fp16 for fp16 and int8 (int8 is
    // a fully connected format), fp32 for fp32. Arithmetic is fp32 either way.
    Precision precision = Precision::Fp32;
    std::string name = "network"; // prefix of debug names
    // Put before each kernel's name in profiles ("mouth: fc1"), where several networks with the same node names
    // are recorded together (the face model's).
    std::string kernelPrefix;
    // Convolutions of the same shapes on independent inputs (the towers of frame t and frame t-k) share one
    // dispatch where their tensors share buffers (plan::Step::siblings).
    bool mergeSiblings = true;
    // Tilings tuned on this device (tuning.hpp: loadTunings), used by the layers whose shapes they were tuned
    // for; the others, and every layer without them, take the ops' rules. Read while the network is created.
    const Tunings* tunings = nullptr;
};

struct NetworkBinding {
    std::string tensor; // a graph input or output name
    TensorView view;
};

class Network;
// A network and its bindings, for Network::recordAll.
struct NetworkRun {
    const Network* network = nullptr;
    std::span<const NetworkBinding> bindings;
};

struct NetworkMemory {
    std::uint64_t weights = 0;     // weights, biases, constants and split-K scratch
    std::uint64_t activations = 0; // the arena of intermediates
    std::uint64_t io = 0;          // the network's own input and output tensors
    std::uint64_t total() const { return weights + activations + io; }
};

struct StepInfo {
    std::string name; // the graph node's name (fused nodes listed in `fused`; siblings joined with " + ")
    std::string fused;
    std::string kernel;
    std::string shapes;
    std::uint64_t flops = 0;
    std::uint64_t weightBytes = 0;
};

class Network {
public:
    static Result<std::unique_ptr<Network>> create(DeviceContext& device, graph::Graph graph,
                                                   const NetworkOptions& options);
    Network(const Network&) = delete;
    Network& operator=(const Network&) = delete;
    ~Network();

    const graph::Graph& graph() const { return graph_; }
    const plan::Plan& plan() const { return plan_; }
    const NetworkOptions& options() const { return options_; }

    std::size_t inputCount() const { return inputs_.size(); }
    std::size_t outputCount() const { return outputs_.size(); }
    const std::string& inputName(std::size_t i) const { return graph_.inputs[i].name; }
    const std::string& outputName(std::size_t i) const { return graph_.outputs[i].name; }
    const TensorView& input(std::size_t i) const { return inputs_[i]; }
    const Tensor& output(std::size_t i) const { return outputs_[i]; }
    Result<std::size_t> inputIndex(std::string_view name) const;
    Result<std::size_t> outputIndex(std::string_view name) const;

    // Records every step; the error says which binding does not fit.
    Result<void> record(Recorder& recorder, std::span<const NetworkBinding> bindings = {}) const;
    // Records several networks together, depth by depth (plan::Step::depth): every network's first layer, then
    // every network's second, so that one barrier serves a layer of each (the face model's three networks: a
    // GPU may overlap them; on lavapipe each barrier after a profiler's timestamp costs a wake-up). The networks
    // must be independent: none may read what another writes.
    static Result<void> recordAll(Recorder& recorder, std::span<const NetworkRun> runs);

    // Runs once on the network's own tensors (recorded on the first call), waiting for the result.
    Result<void> run();
    Result<void> setInput(std::string_view name, std::span<const float> values);
    Result<std::vector<float>> readOutput(std::string_view name) const;

    NetworkMemory memory() const { return memory_; }
    std::vector<StepInfo> steps() const;
    std::uint64_t flops() const;
    // The convolutions and fully connected layers, with the shapes they run at (for tuneLayer), and how many of
    // them run with a tuned tiling (NetworkOptions::tunings).
    std::vector<TunableLayer> tunableLayers() const;
    std::size_t tunedLayerCount() const { return tunedLayers_; }

private:
    Network() = default;
    Result<void> instantiate();
    struct Hazards;
    // The view of each plan root: the arena's, the network's own inputs and outputs, or the bindings'.
    Result<std::vector<TensorView>> rootViews(std::span<const NetworkBinding> bindings) const;
    // Step s, after a barrier where it reads or writes what a step recorded since the last barrier wrote (or
    // writes what one read); with `unlessBarrier`, a step that would need one is not recorded. Whether it was.
    bool recordStep(Recorder& recorder, const std::vector<TensorView>& roots, std::size_t s, Hazards& hazards,
                    bool unlessBarrier) const;

    DeviceContext* device_ = nullptr;
    graph::Graph graph_;
    NetworkOptions options_;
    plan::Plan plan_;
    std::vector<std::unique_ptr<NetworkLayer>> layers_; // one per step (engine/layer.hpp)
    Tensor arena_;
    Tensor inputStorage_;
    std::vector<TensorView> inputs_; // into inputStorage_
    std::vector<Tensor> outputs_;
    NetworkMemory memory_;
    std::size_t tunedLayers_ = 0;

    // For run(): recorded on first use.
    std::unique_ptr<RecordedCommands> runCommands_;
};

} // namespace vkface
