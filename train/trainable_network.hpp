// A face network (face/networks.hpp) in training form: its parameters on the device with their gradients and
// AdaGrad's accumulators, a batched forward, the loss and the backward of every layer, the update. It is made
// from the inference graph itself (face::buildNetwork's, or a model's), whose initializers give the starting
// weights, and it writes the trained weights back into that graph (exportGraph), so the model saved is the
// graph inference loads, metadata and all.
//
// Inputs: one tensor per graph input, in the graph's order (frame_t.large, frame_t.small[, frame_tk.large,
// frame_tk.small]), N x C x H x W; the caller fills them (batch_source.hpp). Output: N x outputs (weights, or
// the neutral network's logit). Target: the same shape.
//
// Towers sharing weights (NetworkConfig::sharedTowers) are refused: their gradients would have to be summed.
#pragma once

#include "engine/graph.hpp"
#include "engine/ops/activation_backward.hpp"
#include "engine/ops/adagrad.hpp"
#include "engine/ops/conv2d_backward.hpp"
#include "engine/ops/fully_connected_backward.hpp"
#include "engine/ops/fully_connected_batched.hpp"
#include "engine/ops/loss.hpp"
#include "engine/ops/maxpool2d.hpp"
#include "engine/ops/maxpool2d_backward.hpp"
#include "face/networks.hpp"

#include <map>
#include <memory>
#include <optional>

namespace vkface::train {

// A parameter's storage: its range in one of the network's three buffers (values, gradients, accumulators),
// which hold every parameter end to end, each starting at a whole 16 floats (so that kernels may read it as vec4
// texels), the gaps zero. One buffer of each kind lets AdaGrad update all parameters in one dispatch. A first fully
// connected matrix can be larger than one binding may be: the ops bind their parameters in chunks.
class ParamBuffer {
public:
    ParamBuffer() = default;
    ParamBuffer(const Buffer* buffer, std::uint64_t offset, Shape shape);
    Result<void> upload(DeviceContext& device, std::span<const float> values) const;
    Result<std::vector<float>> download(DeviceContext& device) const;
    TensorView view() const;
    const Shape& shape() const { return shape_; }

private:
    const Buffer* buffer_ = nullptr;
    std::uint64_t offset_ = 0; // in floats
    Shape shape_;
};

// A parameter (a graph initializer), its gradient and AdaGrad's accumulator.
struct Parameter {
    std::string name;
    ParamBuffer value, grad, accum;
};

class TrainableNetwork {
public:
    static Result<std::unique_ptr<TrainableNetwork>> create(DeviceContext& device, const graph::Graph& graph,
                                                            std::uint32_t batch);
    TrainableNetwork(const TrainableNetwork&) = delete;
    TrainableNetwork& operator=(const TrainableNetwork&) = delete;
    ~TrainableNetwork();

    face::NetworkKind kind() const { return kind_; }
    const face::NetworkConfig& config() const { return config_; }
    std::uint32_t batch() const { return batch_; }
    std::uint32_t outputs() const { return outputs_; }
    ops::LossKind lossKind() const;

    std::size_t inputCount() const;
    const std::string& inputName(std::size_t i) const { return graph_.inputs[i].name; }
    const Tensor& input(std::size_t i) const;
    Tensor& input(std::size_t i);
    // A rest network's tower i >= 2: the difference frame t - rest its convolution read in the last forward
    // (nullptr for other towers).
    const Tensor* restDifference(std::size_t i) const;
    const Tensor& output() const { return y_; }
    const Tensor& target() const { return target_; }
    Tensor& target() { return target_; }
    const Tensor& loss() const { return loss_; }

    // Each records its layers with barriers between them, and ends with one: forward, then the loss of the
    // output against the target with every parameter's gradient, then AdaGrad's update at `rate`.
    void recordForward(Recorder& recorder) const;
    void recordBackward(Recorder& recorder) const;
    void recordUpdate(Recorder& recorder, float rate) const;

    // Parameters by initializer name.
    const std::map<std::string, Parameter>& parameters() const { return params_; }
    std::uint64_t parameterCount() const;
    // The graph with the device's current weights in its initializers.
    Result<graph::Graph> exportGraph() const;
    // AdaGrad's accumulators, all parameters in name order, end to end (a checkpoint's optimizer state).
    Result<std::vector<float>> accumulators() const;
    Result<void> setAccumulators(std::span<const float> values) const;

private:
    struct Impl;
    TrainableNetwork() = default;

    DeviceContext* device_ = nullptr;
    graph::Graph graph_;
    face::NetworkKind kind_ = face::NetworkKind::MouthExpression;
    face::NetworkConfig config_;
    std::uint32_t batch_ = 0, outputs_ = 0;
    Buffer values_, grads_, accums_; // every parameter's (ParamBuffer), end to end
    std::uint64_t paramFloats_ = 0;  // their length, gaps included
    std::map<std::string, Parameter> params_;
    Tensor y_, target_, loss_;
    std::unique_ptr<Impl> impl_;
};

} // namespace vkface::train
