#version 460
// AdaGrad (PyTorch's torch.optim.Adagrad without decay): h += g^2; w -= lr * g / (sqrt(h) + eps).
// The learning rate is a push constant, so a schedule sets it per step without re-recording pipelines.
// Bindings: 0 weights w, 1 gradient g, 2 accumulated squared gradients h (count floats each, at their offsets).
// Dispatch: one invocation per element, groupsFor(count, WG) in x/y.
#include "training.h"
#include "common.glsl"

layout(local_size_x = VKFACE_WG_TRAIN) in;

layout(std430, binding = 0) buffer Weights { float w[]; };
layout(std430, binding = 1) readonly buffer Grad { float g[]; };
layout(std430, binding = 2) buffer Accum { float h[]; };
layout(push_constant) uniform Push { AdagradParams p; };

void main() {
    const uint i = linearGroup() * VKFACE_WG_TRAIN + gl_LocalInvocationID.x;
    if (i >= p.count) {
        return;
    }
    const float grad = g[p.gOffset + i];
    const float acc = h[p.hOffset + i] + grad * grad;
    h[p.hOffset + i] = acc;
    w[p.wOffset + i] -= p.learningRate * grad / (sqrt(acc) + p.epsilon);
}
