// Small helpers for op tests: tensors from host data, poisoned outputs, and one recorded submission.
// They abort the test on an engine error, which in a test is a failure to set up, not the behaviour tested.
#pragma once

#include "engine/recorder.hpp"
#include "engine/tensor.hpp"

#include <functional>
#include <span>
#include <vector>

namespace vkface::testing {

Tensor makeTensor(DeviceContext& device, Shape shape, std::span<const float> values);
// A tensor whose every element is NaN, so an element the kernel does not write fails the comparison.
Tensor makePoisoned(DeviceContext& device, Shape shape);
std::vector<float> download(const Tensor& tensor);
// Records with `record` into one command buffer and runs it; false (with the error printed) on failure.
bool runRecorded(DeviceContext& device, const std::function<void(Recorder&)>& record);

} // namespace vkface::testing
