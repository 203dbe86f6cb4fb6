#version 460
// The first half of recomputing normals: each triangle's area-weighted normal (the cross product of two of its
// edges, not normalised), so that normals.comp sums one vector per adjacent triangle instead of re-reading
// three positions for it.
// Bindings: 0 deformed positions (vec4), 1 triangle indices (uint, 3 per triangle), 2 face normals (vec4).
// Dispatch: one invocation per triangle.
#include "render_config.h"
#include "sparse.glsl"

layout(local_size_x = VKFACE_WG_DEFORM) in;

layout(std430, binding = 0) readonly buffer Positions { vec4 positions[]; };
layout(std430, binding = 1) readonly buffer Indices { uint indices[]; };
layout(std430, binding = 2) writeonly buffer Faces { vec4 faces[]; };
layout(push_constant) uniform Push { DeformParams p; };

void main() {
    const uint t = linearGroup() * VKFACE_WG_DEFORM + gl_LocalInvocationID.x;
    if (t >= p.vertexCount) {
        return;
    }
    const vec3 a = positions[indices[3 * t]].xyz;
    const vec3 b = positions[indices[3 * t + 1]].xyz;
    const vec3 c = positions[indices[3 * t + 2]].xyz;
    faces[t] = vec4(cross(b - a, c - a), 0.0);
}
