// Elementwise Add or Mul (ONNX Add, Mul) of a tensor with a second operand broadcast over it: the same
// shape, one scalar, one item shared by the batch, or one value per batch item. The second operand is
// either another tensor (given to record) or constant values uploaded once.
#pragma once

#include "engine/recorder.hpp"
#include "kernels/config.h"

#include <span>

namespace vkface::ops {

enum class BinaryOp : std::uint32_t { Add = 0, Mul = 1 };
enum class Broadcast : std::uint32_t {
    Same = VKFACE_BROADCAST_SAME,
    Scalar = VKFACE_BROADCAST_SCALAR,
    PerItem = VKFACE_BROADCAST_PER_ITEM,
    PerBatch = VKFACE_BROADCAST_PER_BATCH,
};

class Elementwise {
public:
    // `perItem` elements per batch item of the first operand and of the output.
    static Result<Elementwise> create(DeviceContext& device, BinaryOp op, Broadcast broadcast, std::uint32_t perItem,
                                      std::string_view name);

    // Makes the second operand a constant: 1 value (Scalar) or perItem values (PerItem).
    Result<void> uploadConstant(std::span<const float> values);
    // With a constant second operand.
    void record(Recorder& recorder, const TensorView& a, const TensorView& out) const;
    // With a tensor second operand.
    void record(Recorder& recorder, const TensorView& a, const TensorView& b, const TensorView& out) const;

    bool hasConstant() const { return static_cast<bool>(constant_); }

private:
    void dispatch(Recorder& recorder, const TensorView& a, const BufferBinding& b, std::uint32_t bOffset,
                  std::uint32_t bStride, const TensorView& out) const;

    DeviceContext* device_ = nullptr;
    BinaryOp op_ = BinaryOp::Add;
    Broadcast broadcast_ = Broadcast::Same;
    std::uint32_t perItem_ = 0;
    std::string name_;
    ComputePipeline pipeline_;
    Buffer constant_;
};

} // namespace vkface::ops
