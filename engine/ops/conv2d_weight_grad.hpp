// A convolution's weight and bias gradients over a training batch (kernels/conv2d_weight_grad.comp): register
// blocks over output channels and kernel taps that walk the batch's output rows, the batch split across
// invocations and the splits' partial sums added by a second pass in a fixed order (results reproduce).
//   dW[co][ci][kh][kw] = sum over n, oy, ox of dy[n][co][oy][ox] x[n][ci][oy*s + kh - pad][ox*s + kw - pad]
//   db[co]             = sum over n, oy, ox of dy[n][co][oy][ox]
// No dilation, no fused pool; dW is OIHW. Phases: create (pipelines and the partial sums' storage), record.
#pragma once

#include "engine/ops/conv2d.hpp"

namespace vkface::ops {

// Work per invocation; chosen per shape (conv2dWeightGradTiling), overridable for tuning and tests.
struct Conv2dWeightGradTiling {
    std::uint32_t channelVec4s = 2;   // output channels, in fours
    std::uint32_t kernelRows = 3;     // kernel rows (all its columns)
    std::uint32_t outputsPerRow = 16; // output columns a step
    std::uint32_t splits = 0;         // the batch's splits; 0: enough for the device's threads
    std::uint32_t workgroupSize = 32;
    bool texelInput = true; // x and dy through texel views (where one item fits one)
    // Items a dispatch of partial sums takes at most: 0, as many as a texel view holds (the batch, but on
    // devices with small texel buffers). Fewer exercises the runs that such devices record.
    std::uint32_t itemsPerDispatch = 0;
};
Conv2dWeightGradTiling conv2dWeightGradTiling(const Conv2dConfig& config);

class Conv2dWeightGrad {
public:
    static Result<Conv2dWeightGrad> create(DeviceContext& device, const Conv2dConfig& config, std::string_view name);
    static Result<Conv2dWeightGrad> create(DeviceContext& device, const Conv2dConfig& config,
                                           const Conv2dWeightGradTiling& tiling, std::string_view name);

    // x: the forward's input (config.inputShape); dy: the gradient of the convolution's output; writes dWeights
    // (OIHW) and dBias (outChannels floats). Records two dispatches with a compute barrier between them. The
    // op keeps config.weightSets sets of partial sums: calls with different `set`s may follow one another
    // without a barrier (the towers of one scale), calls with the same one need a barrier between them.
    void record(Recorder& recorder, std::uint32_t set, const TensorView& x, const TensorView& dy,
                const TensorView& dWeights, const TensorView& dBias) const;

    const Conv2dWeightGradTiling& tiling() const { return tiling_; }

private:
    Conv2dConfig config_;
    Conv2dWeightGradTiling tiling_;
    std::string name_;
    std::uint64_t setFloats_ = 0; // a set's partial sums, rounded up to the storage offset alignment
    ComputePipeline partials_, sum_;
    Buffer partial_;
    Buffer unused_; // 16 bytes behind the texel bindings a pass does not read
    TexelView unusedView_;
};

} // namespace vkface::ops
