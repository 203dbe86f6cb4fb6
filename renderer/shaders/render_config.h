// Shared by the renderer's GLSL and C++: workgroup sizes, push constants and the per-frame uniform block, so
// each exists in one place. Push constants hold 4-byte scalars only; the uniform block holds vec4 and mat4
// only, so std140 (GLSL) and GLM's layout (C++) agree on every offset.
//
// Units: metres, Y up, the avatar facing +Z. Colours are linear RGB.
#ifndef VKFACE_RENDERER_RENDER_CONFIG_H
#define VKFACE_RENDERER_RENDER_CONFIG_H

#ifdef __cplusplus
#include <cstdint>
#include <glm/glm.hpp>
namespace vkface::renderer::shaders {
using uint = std::uint32_t;
using vec4 = glm::vec4;
using mat4 = glm::mat4;
#endif

#define VKFACE_WG_RETARGET 64
#define VKFACE_WG_DEFORM 64

// At most this many lights per frame (room lights plus the headset's LEDs), and of them this many give
// specular highlights (each costs every fragment).
#define VKFACE_MAX_LIGHTS 8
#define VKFACE_SPECULAR_LIGHTS 2

// retarget.comp: target weights = bias + M · input weights (M sparse, one CSR row per target).
struct RetargetParams {
    uint targetCount;
    uint inputCount;
    uint inputOffset; // element of the input buffer that holds input weight 0 (a batch item's first weight)
};

// deform.comp, blend_normals.comp, face_normals.comp (vertexCount is then the triangle count), normals.comp.
struct DeformParams {
    uint vertexCount;
};

// mesh.vert, per drawn part: 1 the left eyeball, 2 the right (turned by FrameUniforms::eyeballs), 0 otherwise.
struct MeshParams {
    uint eyeball;
};

struct Light {
    vec4 position; // w = 1: a point light at xyz; w = 0: a directional light coming from direction xyz
    vec4 color;    // rgb: radiant intensity of a point light (per steradian) or irradiance of a directional one
};

struct FrameUniforms {
    mat4 model;          // avatar → world (rigid head pose)
    mat4 viewProj;       // world → clip (Vulkan conventions: y down, depth in [0, 1])
    vec4 cameraPosition; // world, w unused
    vec4 ambientSky;     // rgb irradiance from above (world +Y)
    vec4 ambientGround;  // rgb irradiance from below
    vec4 hair;           // rgb facial-hair colour, a facial-hair density in [0, 1]
    vec4 settings;       // x exposure, y 1 for an infrared (grayscale) camera, z lights, w lights with highlights
    mat4 eyeballs[2];    // avatar → avatar for the left and right eyeball's vertices: the gaze's turn about each
    Light lights[VKFACE_MAX_LIGHTS]; // brightest first: the first settings.w also give specular highlights
};

#ifdef __cplusplus
static_assert(sizeof(Light) == 32);
static_assert(sizeof(FrameUniforms) == 4 * 64 + 5 * 16 + VKFACE_MAX_LIGHTS * 32);
} // namespace vkface::renderer::shaders
#endif

#endif
