// ONNX import and export of engine graphs (graph.hpp), so that a network trained elsewhere (PyTorch) runs on
// the engine and one built here runs in other frameworks (OpenCV's DNN module, ONNX Runtime).
//
// Import reads a ModelProto (ai.onnx opsets 7 to 21) into a Graph of the ops the engine runs: Conv, MaxPool,
// Gemm, MatMul, Add, Mul, Relu, Sigmoid, Flatten, Reshape, Concat, Identity, Dropout. It also accepts:
//   - Constant nodes, which become initializers;
//   - weights as raw_data (little-endian) or typed fields; float32 as is, float16 widened (exactly),
//     float64 rounded to float32 (a value beyond float32's range is an error), int64 and int32 as integer
//     TensorData (isInteger, ints); every other element type is an error naming the tensor;
//   - graph inputs that are also initializers (the pre-IR-4 style), which are dropped from the inputs;
//   - a batch dimension given as a dim_param or a value (read as 1: the batch is chosen when compiling).
// Attributes of type INT, FLOAT, STRING, INTS and FLOATS become graph::Attribute; any other is an error
// naming the node and the attribute. Nodes without a name get one ("<op>_<index>"). metadata_props become
// Graph::metadata. An output whose dimensions are not all known past the batch gets empty dims.
//
// The imported graph is not validated: call Graph::validate() (which also rejects non-finite weights).
// Every error says what is wrong and names the node or tensor; no input makes import crash, and memory
// stays proportional to the size of the file.
//
// Output names also travel as the metadata key blendshape_names, a JSON array of strings (the key Baballonia
// and other face-tracking tools read): export writes it from Graph::metadata's vkface.output_names, and import
// turns it back into vkface.output_names (a model from elsewhere may carry only blendshape_names; one that
// carries both must have them agree), so it never appears in Graph::metadata itself.
//
// Export writes ir_version 7 and opset 13 (ai.onnx), producer "vkface", float weights as raw_data, the batch
// dimension of inputs and outputs as the dim_param "batch", and Graph::metadata as metadata_props. An output
// without dims gets the shape the planner infers (other readers, OpenCV among them, need it); one of a graph
// the planner rejects is written without a shape. Export then import gives back the same graph (weights bit
// for bit), except that input batch sizes read back as 1 and inferred output shapes are filled in.
#pragma once

#include "engine/graph.hpp"

#include <cstddef>
#include <filesystem>
#include <span>
#include <vector>

namespace vkface {

inline constexpr std::int64_t kOnnxExportOpset = 13;
inline constexpr std::int64_t kOnnxExportIrVersion = 7;
inline constexpr std::int64_t kOnnxMinOpset = 7;
inline constexpr std::int64_t kOnnxMaxOpset = 21;
inline constexpr const char* kOnnxBlendshapeNames = "blendshape_names";

Result<graph::Graph> importOnnx(std::span<const std::byte> bytes);
// Errors are prefixed with the path.
Result<graph::Graph> loadOnnx(const std::filesystem::path& path);

Result<std::vector<std::byte>> exportOnnx(const graph::Graph& graph);
// Writes to a temporary file beside `path` and renames it over `path`, so a failed write (a full disk) leaves
// any previous file intact and no partial model behind.
Result<void> saveOnnx(const graph::Graph& graph, const std::filesystem::path& path);

} // namespace vkface
