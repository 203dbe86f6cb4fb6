// The face model's rest reference state (face_model.hpp, "The wearer's rest reference"); only face_model.cpp and
// face_model_rest.cpp see it.
#pragma once

#include "face/face_model.hpp"

namespace vkface::face {

struct FaceModel::Rest {
    ops::RestReference op;
    // Per scale (large, small), at the mouth's preprocessed shapes: the running reference, and this frame's copy
    // that the neutral network reads as rest.*.
    std::array<Tensor, 2> reference, input;
    RestReferenceState state;

    ops::RestReferenceViews views(bool large, const TensorView& frame) const {
        return {.frame = frame, .reference = reference[large ? 0 : 1].view(), .input = input[large ? 0 : 1].view()};
    }
};

} // namespace vkface::face
