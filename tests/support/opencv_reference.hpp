// OpenCV's DNN module as an independent reference for whole networks: a graph exported to ONNX
// (engine/onnx.hpp) runs through cv::dnn and through the engine, and their outputs are compared.
#pragma once

#include "engine/device.hpp"
#include "engine/graph.hpp"
#include "engine/tensor.hpp"
#include "tests/support/reference.hpp"
#include "tools/lib/opencv_dnn.hpp"

#include <cstddef>
#include <map>
#include <span>
#include <string>
#include <vector>

namespace vkface::testing {

using tools::HostTensor;

// Loads ONNX bytes into OpenCV DNN (tools/lib/opencv_dnn.hpp, the benchmark's baseline), sets the named
// inputs and returns the named outputs.
Result<std::map<std::string, HostTensor>> runOpenCvOnnx(std::span<const std::byte> model,
                                                        const std::map<std::string, HostTensor>& inputs,
                                                        const std::vector<std::string>& outputs);

struct OpenCvComparison {
    std::string output;
    std::vector<float> engine;
    Reference opencv; // OpenCV's values, with the magnitudes of the double-precision interpreter
    Comparison comparison;
};

// Exports `g` to ONNX, runs it on the same random inputs in [-1, 1) (from `seed`) through OpenCV and through a
// Network on `device` with `batch` items, and compares every graph output. Errors come from export, OpenCV or
// the engine. The graph must be one the interpreter (graph_reference.hpp) runs.
Result<std::vector<OpenCvComparison>> compareWithOpenCv(DeviceContext& device, const graph::Graph& g,
                                                        std::uint32_t batch, std::uint32_t seed = 1,
                                                        Precision precision = Precision::Fp32);

// compareWithOpenCv as gtest expectations: every output within `tolerance` (relative, as in reference.hpp).
void expectMatchesOpenCv(DeviceContext& device, const graph::Graph& g, std::uint32_t batch, double tolerance,
                         std::uint32_t seed = 1, Precision precision = Precision::Fp32);

} // namespace vkface::testing
