#version 460
// Blendshape deformation, Eq. 1 of the paper: f = b0 + Σ_i w_i (b_i − b0), as a gather over the vertex-major
// sparse deltas, so the cost follows the number of non-zero deltas, not targets × vertices.
// Bindings: 0 target weights (float), 1 neutral positions (float, 3 per vertex), 2 rowStart (uint,
// vertexCount + 1), 3 deltas (DeltaEntry, sparse.glsl), 4 deformed positions (vec4, w = 1).
// Dispatch: one invocation per vertex.
#include "render_config.h"
#include "sparse.glsl"

layout(local_size_x = VKFACE_WG_DEFORM) in;

layout(std430, binding = 0) readonly buffer Weights { float weights[]; };
layout(std430, binding = 1) readonly buffer Base { float base[]; };
layout(std430, binding = 2) readonly buffer RowStart { uint rowStart[]; };
layout(std430, binding = 3) readonly buffer Deltas { DeltaEntry deltas[]; };
layout(std430, binding = 4) writeonly buffer Output { vec4 positions[]; };
layout(push_constant) uniform Push { DeformParams p; };

void main() {
    const uint v = linearGroup() * VKFACE_WG_DEFORM + gl_LocalInvocationID.x;
    if (v >= p.vertexCount) {
        return;
    }
    vec3 pos = vec3(base[3 * v], base[3 * v + 1], base[3 * v + 2]);
    for (uint k = rowStart[v]; k < rowStart[v + 1]; ++k) {
        const DeltaEntry e = deltas[k];
        pos += weights[e.target] * vec3(e.dx, e.dy, e.dz);
    }
    positions[v] = vec4(pos, 1.0);
}
