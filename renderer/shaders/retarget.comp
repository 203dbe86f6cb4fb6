#version 460
// Retargeting: the weights of an avatar's own targets from the rig's weights, on the device, so that the
// networks' output never visits the host. out[t] = bias[t] + Σ_k value[k] · in[inputOffset + column[k]]
// for k in rowStart[t] .. rowStart[t + 1].
// Bindings: 0 input weights (float), 1 rowStart (uint, targetCount + 1), 2 entries (uvec2: column, value
// bits), 3 bias (float, targetCount), 4 target weights (float, targetCount).
// Dispatch: one invocation per target.
#include "render_config.h"
#include "sparse.glsl"

layout(local_size_x = VKFACE_WG_RETARGET) in;

layout(std430, binding = 0) readonly buffer Input { float inputWeights[]; };
layout(std430, binding = 1) readonly buffer RowStart { uint rowStart[]; };
layout(std430, binding = 2) readonly buffer Entries { uvec2 entries[]; };
layout(std430, binding = 3) readonly buffer Bias { float bias[]; };
layout(std430, binding = 4) writeonly buffer Output { float targetWeights[]; };
layout(push_constant) uniform Push { RetargetParams p; };

void main() {
    const uint t = linearGroup() * VKFACE_WG_RETARGET + gl_LocalInvocationID.x;
    if (t >= p.targetCount) {
        return;
    }
    float w = bias[t];
    for (uint k = rowStart[t]; k < rowStart[t + 1]; ++k) {
        const uvec2 e = entries[k];
        w += uintBitsToFloat(e.y) * inputWeights[p.inputOffset + e.x];
    }
    targetWeights[t] = w;
}
