// Concatenation along the feature axis (ONNX Concat on axis 1 of NCHW or NC tensors). Without a copy
// where it can be: a producer writes straight into its slice of the output when given the view
// concatSlices() returns. Concat::record copies the inputs that could not be produced in place.
#pragma once

#include "engine/recorder.hpp"

#include <span>
#include <vector>

namespace vkface::ops {

// The views of `output` that inputs with `perItem[i]` features each occupy, in order. For NCHW inputs
// concatenated on channels, perItem is C*H*W of each input and the slices keep their shapes.
std::vector<TensorView> concatSlices(const TensorView& output, std::span<const Shape> inputShapes);

class Concat {
public:
    static Result<Concat> create(DeviceContext& device, std::string_view name);
    // Copies `input` into `slice` (one of concatSlices()).
    void record(Recorder& recorder, const TensorView& input, const TensorView& slice) const;

private:
    std::string name_;
    ComputePipeline pipeline_;
};

} // namespace vkface::ops
