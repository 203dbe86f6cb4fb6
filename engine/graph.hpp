// The engine's network description: a graph of named tensors and nodes, as in ONNX (the same op names and
// attributes), so that import and export are translations and a graph built in C++ is the same thing as one
// read from a file. Tensors are float32. The first dimension of every input, output and intermediate is the
// batch; initializers (weights) have no batch dimension.
//
// A Graph is plain data: build it, validate() it, then compile it into a Network (network.hpp).
#pragma once

#include "core/result.hpp"

#include <cstdint>
#include <map>
#include <string>
#include <variant>
#include <vector>

namespace vkface::graph {

using Attribute = std::variant<std::int64_t, float, std::string, std::vector<std::int64_t>, std::vector<float>>;

struct Node {
    std::string name;
    std::string op;                  // ONNX operator type: "Conv", "Relu", "Gemm", ...
    std::vector<std::string> inputs; // "" for an omitted optional input
    std::vector<std::string> outputs;
    std::map<std::string, Attribute> attributes;

    bool has(const std::string& attribute) const { return attributes.count(attribute) != 0; }
    // Typed reads; a present attribute of the wrong type is an error naming the node.
    Result<std::int64_t> getInt(const std::string& attribute, std::int64_t fallback) const;
    Result<float> getFloat(const std::string& attribute, float fallback) const;
    Result<std::string> getString(const std::string& attribute, std::string fallback) const;
    Result<std::vector<std::int64_t>> getInts(const std::string& attribute, std::vector<std::int64_t> fallback) const;
};

// Constant tensors: float weights in `values`, or integer tensors (a Reshape's target shape) in `ints`.
struct TensorData {
    std::vector<std::int64_t> dims;
    std::vector<float> values;
    std::vector<std::int64_t> ints;
    bool isInteger = false;
    std::uint64_t elements() const;
};

// A graph input or output. dims[0] is the batch (any value there is ignored: the batch is chosen at compile
// time); the rest are fixed.
struct ValueInfo {
    std::string name;
    std::vector<std::int64_t> dims;
};

struct Graph {
    std::string name;
    std::vector<ValueInfo> inputs;
    std::vector<ValueInfo> outputs;
    std::vector<Node> nodes; // in topological order after validate()
    std::map<std::string, TensorData> initializers;
    std::map<std::string, std::string> metadata; // travels as ONNX metadata_props

    // Checks names, definitions and ordering, and finite weights; sorts the nodes topologically. The error
    // names the node or tensor at fault.
    Result<void> validate();
    std::uint64_t parameterCount() const;
    const Node* producer(const std::string& tensor) const;
    std::vector<const Node*> consumers(const std::string& tensor) const;
};

// Metadata keys the project uses.
inline constexpr const char* kMetaOutputNames = "vkface.output_names"; // comma-separated, e.g. blendshape names
inline constexpr const char* kMetaNetwork = "vkface.network";          // "expression", "neutral", "eye"
inline constexpr const char* kMetaConfig = "vkface.config";            // JSON of the builder's configuration

std::vector<std::string> splitNames(const std::string& commaSeparated);
std::string joinNames(const std::vector<std::string>& names);

} // namespace vkface::graph
