#version 460
// A loss over a batch of predictions p against targets t (FEATURES per item), its value and its gradient:
//   L2:       mean over all elements of (p - t)^2,                              dp = 2 (p - t) / count
//   logistic: mean of max(p, 0) - p t + log(1 + exp(-|p|)) (p a logit, t in [0, 1]), dp = (sigmoid(p) - t) / count
// (count = batch * FEATURES: PyTorch's MSELoss and BCEWithLogitsLoss with mean reduction).
// Bindings: 0 p, 1 t, 2 dp (float views), 3 the loss value (one float at lossOffset).
// Dispatch: one workgroup; its lanes split the elements and add their sums in shared memory in a fixed order.
#include "training.h"

layout(local_size_x = VKFACE_WG_TRAIN) in;

VKFACE_LOSS_CONSTANTS(VKFACE_SPEC_DECLARE) // kernels/training.h

layout(std430, binding = 0) readonly buffer Prediction { float pred[]; };
layout(std430, binding = 1) readonly buffer Target { float target[]; };
layout(std430, binding = 2) writeonly buffer Grad { float grad[]; };
layout(std430, binding = 3) writeonly buffer Value { float lossValue[]; };
layout(push_constant) uniform Push { LossParams p; };

shared float partial[VKFACE_WG_TRAIN];

void main() {
    const uint lane = gl_LocalInvocationID.x;
    const uint count = p.batch * FEATURES;
    const float inv = 1.0 / float(count);
    float sum = 0.0;
    for (uint i = lane; i < count; i += VKFACE_WG_TRAIN) {
        const uint n = i / FEATURES, f = i % FEATURES;
        const float z = pred[p.pOffset + n * p.pBatchStride + f];
        const float t = target[p.tOffset + n * p.tBatchStride + f];
        float value, g;
        if (KIND == VKFACE_LOSS_L2) {
            const float d = z - t;
            value = d * d;
            g = 2.0 * d;
        } else {
            // The stable form: no exp of a large positive argument, and log1p's accuracy near 0 kept by
            // computing log(1 + e) only for e = exp(-|z|) <= 1.
            const float e = exp(-abs(z));
            value = max(z, 0.0) - z * t + log(1.0 + e);
            const float s = z >= 0.0 ? 1.0 / (1.0 + e) : e / (1.0 + e);
            g = s - t;
        }
        grad[p.gOffset + n * p.gBatchStride + f] = g * inv;
        sum += value;
    }
    partial[lane] = sum;
    barrier();
    for (uint half_ = VKFACE_WG_TRAIN / 2; half_ > 0; half_ /= 2) {
        if (lane < half_) {
            partial[lane] += partial[lane + half_];
        }
        barrier();
    }
    if (lane == 0) {
        lossValue[p.lossOffset] = partial[0] * inv;
    }
}
