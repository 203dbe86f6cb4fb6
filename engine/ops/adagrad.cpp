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

Result<Adagrad> Adagrad::create(DeviceContext& device, float epsilon, std::string_view name, bool texelInput) {
    if (!(epsilon > 0.0f)) {
        return makeError(fmt::format("{}: AdaGrad's epsilon must be positive, not {}", name, epsilon));
    }
    Adagrad op;
    op.epsilon_ = epsilon;
    op.texelInput_ = texelInput;
    op.name_ = name;
    using enum BindingKind;
    VKFACE_ASSIGN(op.pipeline_,
                  ComputePipeline::create(
                      device, {.kernel = "adagrad",
                               .constants = kernels::AdagradConstants{.TEXEL_INPUT = texelInput}.values(),
                               .bindings = {StorageBuffer, StorageBuffer, StorageBuffer, UniformTexelBuffer,
                                            UniformTexelBuffer, UniformTexelBuffer},
                               .pushBytes = sizeof(kernels::AdagradParams),
                               .name = fmt::format("{} (adagrad{})", name, texelInput ? ", texel input" : "")}));
    return op;
}

void Adagrad::record(Recorder& recorder, const TensorView& weights, const TensorView& gradient,
                     const TensorView& accumulator, float learningRate) const {
    const std::uint64_t count = weights.shape.elements();
    VKFACE_CHECK(gradient.shape.elements() == count && accumulator.shape.elements() == count);
    VKFACE_CHECK(contiguous(weights) && contiguous(gradient) && contiguous(accumulator));
    DeviceContext& device = recorder.device();
    // Three bindings of a chunk each fit one range (and one texel view); chunks are disjoint, so they need no
    // barrier between them.
    std::uint64_t chunk = device.limits().maxStorageBufferRange / 4;
    chunk -= std::min<std::uint64_t>(chunk, device.limits().minStorageBufferOffsetAlignment);
    if (texelInput_) {
        const std::uint64_t slack = std::max<std::uint64_t>(device.limits().minTexelBufferOffsetAlignment, 4) / 4;
        chunk = std::min<std::uint64_t>(chunk, device.limits().maxTexelBufferElements - slack);
    }
    chunk = std::min<std::uint64_t>(chunk, UINT32_MAX);
    for (std::uint64_t first = 0; first < count; first += chunk) {
        const auto n = static_cast<std::uint32_t>(std::min(chunk, count - first));
        const TensorView vw = flatRange(weights, first, n), vg = flatRange(gradient, first, n),
                         vh = flatRange(accumulator, first, n);
        const BoundView bw = bindView(device, vw), bg = bindView(device, vg), bh = bindView(device, vh);
        // Without texel input the texel bindings still need views: one float of each, never read.
        auto texels = [&](TensorView v) {
            if (!texelInput_) {
                v.shape = Shape{1, 1, 1, 1};
                v.batchStride = 1;
            }
            return recorder.texelView(v);
        };
        const BoundView tw = texels(vw), tg = texels(vg), th = texels(vh);
        const kernels::AdagradParams params{.count = n,
                                            .wOffset = bw.view.offset,
                                            .gOffset = bg.view.offset,
                                            .hOffset = bh.view.offset,
                                            .learningRate = learningRate,
                                            .epsilon = epsilon_,
                                            .wTexel = tw.view.offset,
                                            .gTexel = tg.view.offset,
                                            .hTexel = th.view.offset};
        const BufferBinding buffers[] = {bw.binding, bg.binding, bh.binding, tw.binding, tg.binding, th.binding};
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
