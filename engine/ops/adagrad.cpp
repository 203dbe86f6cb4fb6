#include "engine/ops/adagrad.hpp"

#include "kernels/training.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

namespace vkface::ops {

namespace {
bool contiguous(const TensorView& v) {
    return v.shape.n == 1 || v.batchStride == v.shape.perItem();
}
// Elements [first, first + count) of a contiguous view, as a flat view.
TensorView flatRange(const TensorView& v, std::uint64_t first, std::uint32_t count) {
    TensorView r = v;
    r.offset = static_cast<std::uint32_t>(v.offset + first);
    r.shape = Shape{1, count, 1, 1};
    r.batchStride = count;
    return r;
}
} // namespace

Result<Adagrad> Adagrad::create(DeviceContext& device, float epsilon, std::string_view name) {
    if (!(epsilon > 0.0f)) {
        return makeError(fmt::format("{}: AdaGrad's epsilon must be positive, not {}", name, epsilon));
    }
    Adagrad op;
    op.epsilon_ = epsilon;
    op.name_ = name;
    VKFACE_ASSIGN(op.pipeline_, ComputePipeline::create(device, {.kernel = "adagrad",
                                                                 .bindings = storageBindings(3),
                                                                 .pushBytes = sizeof(kernels::AdagradParams),
                                                                 .name = fmt::format("{} (adagrad)", name)}));
    return op;
}

void Adagrad::record(Recorder& recorder, const TensorView& weights, const TensorView& gradient,
                     const TensorView& accumulator, float learningRate) const {
    const std::uint64_t count = weights.shape.elements();
    VKFACE_CHECK(gradient.shape.elements() == count && accumulator.shape.elements() == count);
    VKFACE_CHECK(contiguous(weights) && contiguous(gradient) && contiguous(accumulator));
    DeviceContext& device = recorder.device();
    // Three bindings of a chunk each fit one range; chunks are disjoint, so they need no barrier between them.
    std::uint64_t chunk = device.limits().maxStorageBufferRange / 4;
    chunk -= std::min<std::uint64_t>(chunk, device.limits().minStorageBufferOffsetAlignment);
    chunk = std::min<std::uint64_t>(chunk, UINT32_MAX);
    for (std::uint64_t first = 0; first < count; first += chunk) {
        const auto n = static_cast<std::uint32_t>(std::min(chunk, count - first));
        const BoundView bw = bindView(device, flatRange(weights, first, n)),
                        bg = bindView(device, flatRange(gradient, first, n)),
                        bh = bindView(device, flatRange(accumulator, first, n));
        const kernels::AdagradParams params{.count = n,
                                            .wOffset = bw.view.offset,
                                            .gOffset = bg.view.offset,
                                            .hOffset = bh.view.offset,
                                            .learningRate = learningRate,
                                            .epsilon = epsilon_};
        const BufferBinding buffers[] = {bw.binding, bg.binding, bh.binding};
        recorder.dispatch(pipeline_, buffers, params, groupsFor(n, VKFACE_WG_TRAIN),
                          {name_, "adagrad", std::to_string(n), std::uint64_t(n) * 6, std::uint64_t(n) * 20});
    }
}

double learningRateAt(std::uint64_t step, std::uint64_t steps, double first, double last) {
    VKFACE_CHECK(steps > 0 && first > 0 && last > 0);
    if (steps == 1) {
        return first;
    }
    const double t = double(std::min(step, steps - 1)) / double(steps - 1);
    return first * std::pow(last / first, t);
}

} // namespace vkface::ops
