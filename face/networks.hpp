// The paper's networks (Section 5) as engine graphs.
//
// Expression network psi_E(I^t, I^(t-k)): each of the two frames at two scales (65x58 and 33x29) goes
// through its own tower, conv 6x6 -> ReLU -> maxpool 2x2 -> conv 6x6 -> ReLU; the four towers are flattened
// and concatenated, then FC 1000 -> ReLU -> FC 1000 -> ReLU -> FC N. The mouth network takes RGB and gives
// the 50 lower-face weights of the rig; the eye network takes the IR camera's gray frames and gives the 7
// eye-region weights. The neutral network psi_N has the same shape on I^t alone and gives one logit: that
// the mouth is expressive (not neutral), as the gate (engine/ops/gate.hpp) expects.
//
// Channel counts are parameters; the "paper" configuration uses 32 filters in both convolutions. The paper's
// ablations are configurations too: 1, 2 or 3 convolutions per tower (Figure 15; the pool follows the first,
// a third convolution has conv2Filters), and expression networks on the current frame only (Figure 13:
// temporal false, inputs frame_t.* alone). A neutral network with `rest` has a second pair of towers on
// rest_diff.* = frame_t.* - rest.* (ONNX Mul by -1 and Add, in the graph), where rest.* is the wearer's rest
// reference that the caller keeps (face/rest_reference.hpp). With
// sharedTowers, frame t and frame t-k go through the same tower weights, so a frame's tower output can be
// computed once and reused k frames later (face_model.hpp).
//
// Tensors are NCHW: a 65x58 (width x height) frame is [N, C, 58, 65].
#pragma once

#include "engine/graph.hpp"

#include <string>

namespace vkface::face {

enum class NetworkKind { MouthExpression, Neutral, EyeExpression };

struct NetworkConfig {
    std::string preset = "paper";
    std::uint32_t conv1Filters = 32;
    std::uint32_t conv2Filters = 32;
    std::uint32_t kernel = 6;
    std::uint32_t pool = 2;
    std::uint32_t hidden = 1000;   // both hidden fully connected layers
    std::uint32_t frameOffset = 3; // k: the second frame is I^(t-k)
    std::uint32_t largeWidth = 65, largeHeight = 58;
    std::uint32_t smallWidth = 33, smallHeight = 29;
    bool sharedTowers = false;
    std::uint32_t convLayers = 2; // per tower: 1, 2 or 3
    bool temporal = true;         // expression networks also take I^(t-k); neutral networks never do
    // Neutral networks only: also the difference between frame t and the wearer's rest reference (inputs
    // rest.large, rest.small), a running mean of the frames the network itself called neutral
    // (face/rest_reference.hpp). Not in the paper: models/README.md, "The neutral network".
    bool rest = false;
};

NetworkConfig paperConfig();
// A configuration of the same shape, small enough for fast tests.
NetworkConfig smallConfig();
// The configuration of the models in the repository's models/: real-time on a CPU driver (models/README.md).
NetworkConfig shippedConfig();
Result<NetworkConfig> configByName(std::string_view name); // "paper", "small" or "shipped"
// Sets the large and small inputs from "40x35,20x18" (width x height each), checking that the towers fit.
Result<void> setInputSizes(NetworkConfig& config, std::string_view text);
std::string toJson(const NetworkConfig& config);
Result<NetworkConfig> configFromJson(const std::string& json);

const char* kindName(NetworkKind kind); // "mouth", "neutral", "eye"
Result<NetworkKind> kindByName(std::string_view name);
std::uint32_t inputChannels(NetworkKind kind);
std::uint32_t outputCount(NetworkKind kind);
bool usesTwoFrames(NetworkKind kind);
// Whether the network of this kind and configuration takes frame t-k (config.temporal for expressions).
bool usesTwoFrames(NetworkKind kind, const NetworkConfig& config);

// Whether the network takes the wearer's rest reference (a neutral network with config.rest).
bool usesRest(NetworkKind kind, const NetworkConfig& config);
// Frames a network's towers read: 2 (t and t-k, or t and the rest reference) or 1.
std::uint32_t framePairs(NetworkKind kind, const NetworkConfig& config);

// Input and output tensor names.
std::string frameInput(bool previous, bool large);    // "frame_t.large", "frame_tk.small", ...
std::string restInput(bool large);                    // "rest.large", "rest.small"
std::string restDifference(bool large);               // "rest_diff.large": frame_t.large - rest.large, in the graph
std::string towerFeatures(bool previous, bool large); // the flattened tower outputs, e.g. "frame_t.large.features"
std::string networkOutput(NetworkKind kind);          // "weights" or "expressive_logit"

// Builds the network with weights drawn from a fixed seed (He-uniform weights, PyTorch-style biases), and
// the metadata (output names from the rig, kind, configuration) that travels with the model.
Result<graph::Graph> buildNetwork(NetworkKind kind, const NetworkConfig& config, std::uint32_t seed);

// The network's kind and configuration from its metadata (as buildNetwork wrote it).
Result<NetworkKind> networkKind(const graph::Graph& g);
Result<NetworkConfig> networkConfig(const graph::Graph& g);

} // namespace vkface::face
