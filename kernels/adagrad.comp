#version 460
// AdaGrad (PyTorch's torch.optim.Adagrad without decay): h += g^2; w -= lr * g / (sqrt(h) + eps).
// The learning rate is a push constant, so a schedule sets it per step without re-recording pipelines.
// Bindings: 0 weights w, 1 gradient g, 2 accumulated squared gradients h (count floats each, at their offsets);
// with TEXEL_INPUT, w, g and h are read through R32F uniform texel buffers 3, 4, 5 (a CPU driver gathers texels
// in vectors and loads storage buffers a lane at a time) at offsets of their own, and written through 0 and 2.
// Dispatch: one invocation per element, groupsFor(count, WG) in x/y.
#include "training.h"
#include "common.glsl"

layout(local_size_x = VKFACE_WG_TRAIN) in;

VKFACE_ADAGRAD_CONSTANTS(VKFACE_SPEC_DECLARE) // kernels/training.h

layout(std430, binding = 0) buffer Weights { float w[]; };
layout(std430, binding = 1) readonly buffer Grad { float g[]; };
layout(std430, binding = 2) buffer Accum { float h[]; };
layout(binding = 3) uniform samplerBuffer wTexels;
layout(binding = 4) uniform samplerBuffer gTexels;
layout(binding = 5) uniform samplerBuffer hTexels;
layout(push_constant) uniform Push { AdagradParams p; };

void main() {
    const uint i = linearGroup() * VKFACE_WG_TRAIN + gl_LocalInvocationID.x;
    if (i >= p.count) {
        return;
    }
    const float grad = TEXEL_INPUT ? texelFetch(gTexels, int(p.gTexel + i)).x : g[p.gOffset + i];
    const float weight = TEXEL_INPUT ? texelFetch(wTexels, int(p.wTexel + i)).x : w[p.wOffset + i];
    const float acc = (TEXEL_INPUT ? texelFetch(hTexels, int(p.hTexel + i)).x : h[p.hOffset + i]) + grad * grad;
    h[p.hOffset + i] = acc;
    w[p.wOffset + i] = weight - p.learningRate * grad / (sqrt(acc) + p.epsilon);
}
