// Compilation of a Graph into steps, without a device: shape inference, the mapping of ONNX ops to the
// engine's kernels, fusion (Conv + ReLU + MaxPool; Gemm + ReLU; MatMul + Add), tensors that share storage (Flatten,
// Reshape, in-place activations, and concatenations whose inputs are written straight into their slices), and the
// placement of intermediates in one arena, reused by lifetime.
//
// Storage: every value lives in a root at an offset within each batch item. A root is a graph input, a graph
// output (both bound to caller views when the network is recorded) or an interval of the arena.
#pragma once

#include "engine/graph.hpp"
#include "engine/layer.hpp"
#include "engine/tensor.hpp"

#include <any>
#include <string>
#include <vector>

namespace vkface::plan {

enum class RootKind { Input, Output, Arena };

struct Root {
    RootKind kind = RootKind::Arena;
    std::size_t io = 0;            // index into the graph's inputs or outputs
    std::uint32_t perItem = 0;     // elements per batch item
    std::uint64_t arenaOffset = 0; // elements (Arena roots)
    int firstStep = -1, lastStep = -1;
    bool merged = false; // its values moved into a concatenation's root
};

struct Value {
    std::string name;
    Shape shape;                    // with the batch
    std::vector<std::int64_t> dims; // ONNX dims, batch first
    int root = -1;
    std::uint32_t itemOffset = 0; // within each batch item of the root
};

struct Step {
    const OpKind* kind = nullptr; // engine/layer.hpp: what the step is, how it is instantiated and recorded
    std::string name;             // the ONNX node's name (the first node of a fused group)
    std::string fused;            // names of nodes folded into this step, for reports
    std::vector<int> inputs;
    int output = -1;
    std::string weights, bias; // initializer names, where the kind uploads weights
    // Where the input's features are stored in another order than the graph's (a concatenation whose equal-shaped
    // inputs, the outputs of one merged convolution, lie side by side), for kinds with OpKind::anyInputOrder:
    // stored feature s is the graph's feature inputOrder[s]. Empty: the graph's order.
    std::vector<std::uint32_t> inputOrder;
    // The kind's own description of the step (ops::Conv2dConfig for conv2d, ...): set by its lowering, read by
    // its instantiation.
    std::any params;

    // Steps of the same kind and shapes on inputs that do not depend on this step's output or on each other (the
    // towers of frame t and frame t-k), run in this step's dispatch (OpKind::shareDispatch). Each has its own
    // name, input, output, weights and bias; `weightSet` numbers the distinct weights (siblings that use the
    // same initializers share a set).
    std::vector<Step> siblings;
    std::uint32_t weightSet = 0;
    // 0 for a step that reads no other step's output; else one more than the deepest step it must follow.
    std::uint32_t depth = 0;

    std::string label() const;        // the name, and the siblings' names: "a + b"
    std::uint32_t weightSets() const; // distinct weight sets of the step and its siblings
    bool is(std::string_view kindName) const { return kind && kind->name == kindName; }
    template <class T>
    const T& as() const {
        const T* p = std::any_cast<T>(&params);
        VKFACE_CHECK_MSG(p, "a step's params are not of the type its kind uses");
        return *p;
    }
    template <class T>
    T& as() {
        T* p = std::any_cast<T>(&params);
        VKFACE_CHECK_MSG(p, "a step's params are not of the type its kind uses");
        return *p;
    }
};

struct Plan {
    std::uint32_t batch = 1;
    std::vector<Value> values;
    std::vector<Root> roots;
    std::vector<Step> steps;
    std::vector<int> inputValues;  // in graph input order
    std::vector<int> outputValues; // in graph output order
    std::uint64_t arenaElements = 0;

    int find(const std::string& value) const;
};

// The graph must have been validated. Errors name the node and what is unsupported or inconsistent. With
// `mergeSiblings`, convolutions of the same shapes on independent inputs become one step (Step::siblings).
Result<Plan> planNetwork(const graph::Graph& graph, std::uint32_t batch, bool mergeSiblings = true);

} // namespace vkface::plan
