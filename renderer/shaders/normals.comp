#version 460
// Normals recomputed after deformation: each vertex sums the area-weighted normals (face_normals.comp) of the
// triangles around it and of those around the vertices welded to it (same position and rest normal), read
// from a precomputed vertex → triangles adjacency. A gather, so no float atomics are needed.
// Bindings: 0 face normals (vec4), 1 adjacency rowStart (uint, vertexCount + 1), 2 adjacent triangles
// (uint), 3 normals (vec4, w = 0).
// Dispatch: one invocation per vertex.
#include "render_config.h"
#include "sparse.glsl"

layout(local_size_x = VKFACE_WG_DEFORM) in;

layout(std430, binding = 0) readonly buffer Faces { vec4 faces[]; };
layout(std430, binding = 1) readonly buffer RowStart { uint rowStart[]; };
layout(std430, binding = 2) readonly buffer Triangles { uint triangles[]; };
layout(std430, binding = 3) writeonly buffer Output { vec4 normals[]; };
layout(push_constant) uniform Push { DeformParams p; };

void main() {
    const uint v = linearGroup() * VKFACE_WG_DEFORM + gl_LocalInvocationID.x;
    if (v >= p.vertexCount) {
        return;
    }
    vec3 n = vec3(0.0);
    for (uint k = rowStart[v]; k < rowStart[v + 1]; ++k) {
        n += faces[triangles[k]].xyz;
    }
    const float len = length(n);
    normals[v] = vec4(len > 1e-20 ? n / len : vec3(0.0, 0.0, 1.0), 0.0);
}
