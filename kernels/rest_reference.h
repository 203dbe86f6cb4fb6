// Shared by GLSL and C++: the push constants, controls and specialization constants of the rest reference's
// kernel (rest_reference.comp, engine/ops/rest_reference.hpp), as config.h holds the network kernels'.
// Members are 4-byte scalars only, so std430 and C++ agree on every offset.
#ifndef VKFACE_KERNELS_REST_REFERENCE_H
#define VKFACE_KERNELS_REST_REFERENCE_H

#include "config.h"

#ifdef __cplusplus
#include <cstdint>
namespace vkface::kernels {
using uint = std::uint32_t;
#endif

// The rule's settings and this frame's restart live in a host-visible buffer that the host sets before each
// submission, so that the commands are recorded once.
struct RestReferenceControls {
    float rate;      // how far a frame called neutral moves the reference toward it
    float threshold; // called neutral: logit < -threshold
    uint restart;    // nonzero: this frame starts the reference
};

struct RestReferenceParams {
    uint count; // elements of one batch item
    uint frameOffset;
    uint referenceOffset;
    uint inputOffset;
    uint logitOffset;
};

#define VKFACE_REST_REFERENCE_START 0 // input = restart ? frame : reference
#define VKFACE_REST_REFERENCE_MOVE 1  // reference = input, moved toward the frame if called neutral
#define VKFACE_REST_REFERENCE_CONSTANTS(X) X(0, uint, MODE, VKFACE_REST_REFERENCE_START)
VKFACE_KERNEL_CONSTANTS(RestReferenceConstants, VKFACE_REST_REFERENCE_CONSTANTS)

#ifdef __cplusplus
} // namespace vkface::kernels
#endif

#endif
