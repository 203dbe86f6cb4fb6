// Helpers shared by the renderer's compute shaders (GLSL only).
#ifndef VKFACE_RENDERER_SPARSE_GLSL
#define VKFACE_RENDERER_SPARSE_GLSL

// The linear workgroup index of a grid folded into y (as the engine's kernels fold theirs).
uint linearGroup() {
    return gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x;
}

// One non-zero of a vertex-major sparse delta matrix: the delta of vertex v (the row) for target `target`.
struct DeltaEntry {
    uint target;
    float dx;
    float dy;
    float dz;
};

#endif
