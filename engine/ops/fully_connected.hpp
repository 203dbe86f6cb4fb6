// Fully connected layer (ONNX Gemm with a weight matrix, MatMul + Add): y = act(W x + b) for each of up to
// maxBatch input rows. Weights are given as [outFeatures][inFeatures] (PyTorch's Linear layout) and stored
// K-major, packed as the precision says (fp32, fp16, or int8 with a scale per output: tensor.hpp);
// arithmetic is fp32. A weight matrix larger than one storage-buffer binding (128 MiB on lavapipe: the paper
// network's first layer is 150 MB in fp32) is split by output features into chunks that each fit, one
// dispatch per chunk. A layer whose input features one subgroup can cover takes one pass; a wider one leaves
// partial sums, which the last workgroup of each output group adds up in the same dispatch (or, with
// FullyConnectedTiling::fusedSum off, a second dispatch).
#pragma once

#include "engine/recorder.hpp"

#include <span>

namespace vkface::ops {

struct FullyConnectedConfig {
    std::uint32_t inFeatures = 1;
    std::uint32_t outFeatures = 1;
    bool relu = false;
    Precision precision = Precision::Fp32;
    std::uint32_t maxBatch = 1;      // the largest batch record() will be given
    std::uint64_t maxChunkBytes = 0; // 0: the device's maxStorageBufferRange
};

// Work split; chosen per shape and device (fullyConnectedTiling), overridable for tuning.
struct FullyConnectedTiling {
    std::uint32_t kSteps = 16;       // input features per invocation (straight-line)
    std::uint32_t words = 2;         // 16-byte weight loads per invocation per input feature
    std::uint32_t batchTile = 1;     // batch items per invocation (weights loaded once for all of them)
    bool subgroupReduce = true;      // add lanes' sums with subgroupAdd (where the device has it)
    bool texelWeights = true;        // read weights through a uniform texel buffer (where a chunk fits one view)
    bool texelInput = true;          // read the input through a texel view (where one item fits one view)
    std::uint32_t workgroupSize = 0; // invocations per workgroup; 0: VKFACE_WG_FC
    bool fusedSum = true;            // partial sums added up by the last workgroup, not a second dispatch
    bool unrollSteps = false;        // the loop over an invocation's kSteps input features unrolled
    // With texelInput, four consecutive input features per fetch (an RGBA32F view; see fully_connected.comp
    // QUAD_ORDER): where inFeatures and kSteps are multiples of 4. An input view whose offset or batch stride
    // is not gets its features fetched one by one, by a second pipeline.
    bool vec4Input = false;
};
FullyConnectedTiling fullyConnectedTiling(const FullyConnectedConfig& config, const DeviceContext& device);
// The weight bytes of one output group (one invocation's outputs over all input features) in the layout the
// kernel reads, padded; a chunk of weights (FullyConnectedConfig::maxChunkBytes) holds whole groups.
std::uint64_t fullyConnectedGroupBytes(const FullyConnectedConfig& config, const FullyConnectedTiling& tiling,
                                       const DeviceContext& device);

class FullyConnected {
public:
    static Result<FullyConnected> create(DeviceContext& device, const FullyConnectedConfig& config,
                                         std::string_view name);
    static Result<FullyConnected> create(DeviceContext& device, const FullyConnectedConfig& config,
                                         const FullyConnectedTiling& tiling, std::string_view name);

    // weights: [outFeatures][inFeatures]; bias: outFeatures values or empty for none.
    Result<void> upload(std::span<const float> weights, std::span<const float> bias);
    // input: N x inFeatures (any shape with that many features per item); output: N x outFeatures.
    void record(Recorder& recorder, const TensorView& input, const TensorView& output) const;

    const FullyConnectedConfig& config() const { return config_; }
    const FullyConnectedTiling& tiling() const { return tiling_; }
    std::size_t chunkCount() const { return chunks_.size(); }
    std::uint64_t flops(std::uint32_t batch) const;
    std::uint64_t weightBytes() const;
    // One dispatch per chunk that writes the outputs, without a second pass over partial sums (either
    // because there are none, or because the last workgroup of each output group adds them up).
    bool onePass() const { return partials() == 1 || tiling_.fusedSum; }

private:
    struct Chunk {
        std::uint32_t featureBegin = 0;
        std::uint32_t features = 0;
        std::uint32_t groups = 0;
        ComputePipeline pipeline;
        // With vec4Input, the same kernel fetching the input feature by feature, for input views that are not
        // 16-byte aligned.
        ComputePipeline unalignedInput;
    };

    PipelineDesc pipelineDesc(const Chunk& chunk, std::uint32_t phase, bool vec4Input) const;

    std::uint32_t outputsPerInvocation() const;
    const TexelView& texels(std::size_t chunk) const;
    std::uint32_t slices() const;   // invocations that share one output group's input features
    std::uint32_t partials() const; // partial sums per output (1: the invocations write the outputs)

    DeviceContext* device_ = nullptr;
    FullyConnectedConfig config_;
    FullyConnectedTiling tiling_;
    std::uint32_t laneBlock_ = 1; // slices per block of the weight layout (fully_connected.comp LANE_BLOCK)
    std::string name_;
    std::vector<Chunk> chunks_;
    ComputePipeline reduce_;
    SplitBuffer weights_;
    std::vector<TexelView> weightTexels_; // one view per chunk, or one of bias_ when !texelWeights
    TexelView biasTexels_;                // float texels over bias_: the input texel binding when !texelInput
    Buffer bias_;
    Buffer scales_; // int8: one per output; otherwise a placeholder binding
    Buffer scratch_;
    Buffer counters_; // FullyConnectedTiling::fusedSum: one per batch tile and output group, zero at rest
};

} // namespace vkface::ops
