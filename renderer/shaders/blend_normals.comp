#version 460
// Normals of an avatar whose targets carry their own normal deltas (glTF NORMAL targets): the same sparse
// gather as deform.comp over the normal deltas, then normalised.
// Bindings: 0 target weights (float), 1 neutral normals (float, 3 per vertex), 2 rowStart (uint,
// vertexCount + 1), 3 normal deltas (DeltaEntry), 4 normals (vec4, w = 0).
// Dispatch: one invocation per vertex.
#include "render_config.h"
#include "sparse.glsl"

layout(local_size_x = VKFACE_WG_DEFORM) in;

layout(std430, binding = 0) readonly buffer Weights { float weights[]; };
layout(std430, binding = 1) readonly buffer Base { float base[]; };
layout(std430, binding = 2) readonly buffer RowStart { uint rowStart[]; };
layout(std430, binding = 3) readonly buffer Deltas { DeltaEntry deltas[]; };
layout(std430, binding = 4) writeonly buffer Output { vec4 normals[]; };
layout(push_constant) uniform Push { DeformParams p; };

void main() {
    const uint v = linearGroup() * VKFACE_WG_DEFORM + gl_LocalInvocationID.x;
    if (v >= p.vertexCount) {
        return;
    }
    vec3 n = vec3(base[3 * v], base[3 * v + 1], base[3 * v + 2]);
    for (uint k = rowStart[v]; k < rowStart[v + 1]; ++k) {
        const DeltaEntry e = deltas[k];
        n += weights[e.target] * vec3(e.dx, e.dy, e.dz);
    }
    const float len = length(n);
    normals[v] = vec4(len > 1e-12 ? n / len : vec3(0.0, 0.0, 1.0), 0.0);
}
