// Helpers shared by the kernels (GLSL only).
#ifndef VKFACE_COMMON_GLSL
#define VKFACE_COMMON_GLSL

// The linear workgroup index of a grid folded into y (see VKFACE_MAX_GROUPS_X in config.h).
uint linearGroup() {
    return gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x;
}

#endif
