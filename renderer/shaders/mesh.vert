#version 460
// The avatar's vertices: deformed positions and normals (written by the deform passes), and per-vertex
// material (static). Inputs: binding 0 position (vec4), binding 1 normal (vec4), binding 2 material
// (albedo + roughness, rest position + facial-hair density, occlusion/specular/infrared/wrap).
// Set 0 binding 0: FrameUniforms (render_config.h); push constants: MeshParams (the part's eyeball, which the
// gaze turns rigidly: an eyeball does not deform, so its turn is exact here rather than a blend of shapes).
//
// Diffuse light is gathered here, per vertex: the meshes are dense (a few pixels a triangle) and lavapipe
// shades fragments on the CPU, so this halves a frame's cost; specular highlights stay per fragment.
#include "render_config.h"
#include "lighting.glsl"

layout(location = 0) in vec4 inPosition;
layout(location = 1) in vec4 inNormal;
layout(location = 2) in vec4 inAlbedo;
layout(location = 3) in vec4 inRest;
layout(location = 4) in vec4 inExtra;

layout(std140, set = 0, binding = 0) uniform Frame { FrameUniforms frame; };
layout(push_constant) uniform Params { MeshParams params; };

layout(location = 0) out vec3 outWorld;
layout(location = 1) out vec3 outNormal;
layout(location = 2) out vec4 outAlbedo;
layout(location = 3) out vec4 outRest;
layout(location = 4) out vec4 outExtra;
layout(location = 5) out vec3 outIrradiance; // diffuse irradiance / π: multiply by albedo for radiance

void main() {
    vec4 local = vec4(inPosition.xyz, 1.0);
    vec3 localNormal = inNormal.xyz;
    if (params.eyeball > 0u) {
        const mat4 turn = frame.eyeballs[params.eyeball - 1u];
        local = turn * local;
        localNormal = mat3(turn) * localNormal;
    }
    const vec4 world = frame.model * local;
    // The model matrix is rigid (a head pose), so its rotation part transforms normals too.
    const vec3 n = normalize(mat3(frame.model) * localNormal);
    const float wrap = inExtra.w;
    vec3 irradiance = mix(frame.ambientGround.rgb, frame.ambientSky.rgb, n.y * 0.5 + 0.5);
    const int count = int(frame.settings.z);
    for (int i = 0; i < count; ++i) {
        vec3 l, radiance;
        lightAt(frame.lights[i], world.xyz, l, radiance);
        irradiance += max((dot(n, l) + wrap) / (1.0 + wrap), 0.0) * radiance;
    }
    outWorld = world.xyz;
    outNormal = n;
    outAlbedo = inAlbedo;
    outRest = inRest;
    outExtra = inExtra;
    outIrradiance = irradiance / kPi;
    gl_Position = frame.viewProj * world;
}
