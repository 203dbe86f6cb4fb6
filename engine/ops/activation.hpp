// ReLU, sigmoid or a clamp to [0, 1], elementwise over one tensor view (in place when input and output are the same
// view). UnitRange is what the face model applies to the eye network's weights, which a rig takes only in [0, 1]
// (the mouth's are clamped inside the gate); it has no gradient op: no trained graph contains it.
#pragma once

#include "engine/recorder.hpp"

namespace vkface::ops {

enum class ActivationKind : std::uint32_t { Relu = 0, Sigmoid = 1, UnitRange = 2 };

class Activation {
public:
    // `perItem` elements per batch item.
    static Result<Activation> create(DeviceContext& device, ActivationKind kind, std::uint32_t perItem,
                                     std::string_view name);

    void record(Recorder& recorder, const TensorView& input, const TensorView& output) const;

    ActivationKind kind() const { return kind_; }
    std::uint32_t perItem() const { return perItem_; }

private:
    ActivationKind kind_ = ActivationKind::Relu;
    std::uint32_t perItem_ = 0;
    std::string name_;
    ComputePipeline pipeline_;
};

const char* activationName(ActivationKind kind);

} // namespace vkface::ops
