// Helpers shared by the kernels (GLSL only).
#ifndef VKFACE_COMMON_GLSL
#define VKFACE_COMMON_GLSL

// The linear workgroup index of a grid folded into y (see VKFACE_MAX_GROUPS_X in config.h).
uint linearGroup() {
    return gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x;
}

// ReLU that keeps NaN: max(x, 0.0) may return 0 for NaN on some drivers, which would hide a bad input.
float relu(float x) {
    return x > 0.0 ? x : (isnan(x) ? x : 0.0);
}
// Clamp to [0, 1], the range of blendshape weights (the paper's Eq. 1), keeping NaN for the same reason.
float unitRange(float x) {
    return isnan(x) ? x : clamp(x, 0.0, 1.0);
}
vec4 relu(vec4 x) {
    return mix(max(x, vec4(0.0)), x, bvec4(isnan(x)));
}

#endif
