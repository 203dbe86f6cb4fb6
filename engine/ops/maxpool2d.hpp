// 2-D max pooling (ONNX MaxPool): kernel, stride, padding, dilation, floor or ceil output size.
// Padded positions never win; a NaN in a window makes its output NaN.
#pragma once

#include "engine/recorder.hpp"
#include "kernels/config.h"

namespace vkface::ops {

struct MaxPool2dConfig {
    std::uint32_t channels = 1, inHeight = 1, inWidth = 1;
    std::uint32_t kernelH = 2, kernelW = 2;
    std::uint32_t strideH = 2, strideW = 2;
    std::uint32_t padTop = 0, padLeft = 0, padBottom = 0, padRight = 0;
    std::uint32_t dilationH = 1, dilationW = 1;
    bool ceilMode = false;

    std::uint32_t outHeight() const;
    std::uint32_t outWidth() const;
    Shape inputShape(std::uint32_t batch) const { return {batch, channels, inHeight, inWidth}; }
    Shape outputShape(std::uint32_t batch) const { return {batch, channels, outHeight(), outWidth()}; }
};

Result<void> validate(const MaxPool2dConfig& config);
// The kernels' specialization constants for `config` (maxpool2d and maxpool2d_backward share them).
kernels::MaxPool2dConstants specialization(const MaxPool2dConfig& config);

class MaxPool2d {
public:
    static Result<MaxPool2d> create(DeviceContext& device, const MaxPool2dConfig& config, std::string_view name);
    void record(Recorder& recorder, const TensorView& input, const TensorView& output) const;
    const MaxPool2dConfig& config() const { return config_; }

private:
    MaxPool2dConfig config_;
    std::string name_;
    ComputePipeline pipeline_;
};

} // namespace vkface::ops
