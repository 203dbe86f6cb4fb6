// Compilation of a Graph into steps, without a device: shape inference, the mapping of ONNX ops to the
// engine's kernels, fusion (Conv + ReLU + MaxPool; Gemm + ReLU; MatMul + Add), tensors that share storage (Flatten,
// Reshape, in-place activations, and concatenations whose inputs are written straight into their slices), and the
// placement of intermediates in one arena, reused by lifetime.
//
// Storage: every value lives in a root at an offset within each batch item. A root is a graph input, a graph
// output (both bound to caller views when the network is recorded) or an interval of the arena.
#pragma once

#include "engine/graph.hpp"
#include "engine/ops/activation.hpp"
#include "engine/ops/conv2d.hpp"
#include "engine/ops/elementwise.hpp"
#include "engine/ops/maxpool2d.hpp"
#include "engine/tensor.hpp"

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

enum class StepKind { Conv2d, MaxPool2d, FullyConnected, Activation, Elementwise, Copy };

struct Step {
    StepKind kind = StepKind::Copy;
    std::string name;  // the ONNX node's name (the first node of a fused group)
    std::string fused; // names of nodes folded into this step, for reports
    std::vector<int> inputs;
    int output = -1;

    ops::Conv2dConfig conv;
    ops::MaxPool2dConfig pool;
    ops::ActivationKind activation = ops::ActivationKind::Relu;
    ops::BinaryOp binary = ops::BinaryOp::Add;
    ops::Broadcast broadcast = ops::Broadcast::Same;
    // Fully connected: weights as [out][in] after folding transB and alpha; bias scaled by beta.
    std::uint32_t inFeatures = 0, outFeatures = 0;
    bool relu = false;
    std::string weights, bias; // initializer names
    // Where the input's features are stored in another order than the graph's (a concatenation whose equal-shaped
    // inputs, the outputs of one merged convolution, lie side by side): stored feature s is the graph's feature
    // inputOrder[s], and the weights' columns follow. Empty: the graph's order.
    std::vector<std::uint32_t> inputOrder;
    bool transposeWeights = false; // the initializer is [in][out]
    float weightScale = 1.0f, biasScale = 1.0f;
    std::string constant; // elementwise constant operand

    // Convolutions of the same shapes on inputs that do not depend on this step's output or on each other (the
    // towers of frame t and frame t-k), run in this step's dispatch (Conv2d only). Each has its own name,
    // input, output, weights and bias; `weightSet` numbers the distinct weights (siblings that use the same
    // initializers share a set), and conv.weightSets of the leading step counts them.
    std::vector<Step> siblings;
    std::uint32_t weightSet = 0;
    // 0 for a step that reads no other step's output; else one more than the deepest step it must follow.
    std::uint32_t depth = 0;

    std::string label() const; // the name, and the siblings' names: "a + b"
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
