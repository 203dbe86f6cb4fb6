#version 460
// Shading: per-vertex diffuse irradiance (Lambert with a little wrap for skin, sky/ground ambient; mesh.vert)
// times the albedo, plus GGX specular with Schlick's Fresnel from the frame's first, brightest lights, all
// scaled by baked occlusion, then exposure and a soft shoulder. Facial hair is a stipple of short dark hairs
// placed by a hash of the rest position, so it sticks to the skin as the face moves. An infrared camera sees
// each material's infrared reflectance in gray instead of its colour.
#include "render_config.h"
#include "lighting.glsl"

layout(location = 0) in vec3 inWorld;
layout(location = 1) in vec3 inNormal;
layout(location = 2) in vec4 inAlbedo; // linear rgb, a roughness
layout(location = 3) in vec4 inRest;   // neutral position, w facial-hair density
layout(location = 4) in vec4 inExtra;  // x occlusion, y specular scale, z infrared reflectance, w diffuse wrap
layout(location = 5) in vec3 inIrradiance;

layout(std140, set = 0, binding = 0) uniform Frame { FrameUniforms frame; };

layout(location = 0) out vec4 outColor;

uint hash3(uvec3 v) {
    uint h = v.x * 0x8da6b343u ^ v.y * 0xd8163841u ^ v.z * 0xcb1ab31fu;
    h ^= h >> 16;
    h *= 0x7feb352du;
    h ^= h >> 15;
    h *= 0x846ca68bu;
    h ^= h >> 16;
    return h;
}

// GGX distribution and Schlick-Smith visibility (in one division) with Schlick's Fresnel, times n·l.
vec3 specular(Light light, vec3 n, vec3 v, float nv, float alpha, float f0) {
    vec3 l, radiance;
    lightAt(light, inWorld, l, radiance);
    const float nl = max(dot(n, l), 0.0);
    const vec3 h = normalize(l + v);
    const float nh = max(dot(n, h), 0.0);
    const float m = 1.0 - max(dot(v, h), 0.0);
    const float fresnel = f0 + (1.0 - f0) * (m * m) * (m * m) * m;
    const float a2 = alpha * alpha;
    const float k = alpha * 0.5;
    const float d = nh * nh * (a2 - 1.0) + 1.0;
    const float spec = a2 * fresnel / (4.0 * kPi * d * d * (nl * (1.0 - k) + k) * (nv * (1.0 - k) + k));
    return spec * nl * radiance;
}

void main() {
    vec3 n = normalize(inNormal);
    if (!gl_FrontFacing) {
        n = -n;
    }
    const bool infrared = frame.settings.y > 0.5;
    vec3 albedo = infrared ? vec3(inExtra.z) : inAlbedo.rgb;
    float roughness = inAlbedo.a;

    const float hairDensity = frame.hair.a * inRest.w;
    if (hairDensity > 0.0) {
        // Cells of 0.35 mm; a cell holds a hair with probability `hairDensity`, a dot at a random place in it.
        const vec3 at = inRest.xyz / 0.00035;
        const uint h = hash3(uvec3(ivec3(floor(at)) + ivec3(1 << 20)));
        const vec3 place = vec3(float((h >> 16) & 0xffu), float(h >> 24), float((h >> 8) & 0xffu)) / 255.0;
        if (float(h & 0xffffu) / 65535.0 < hairDensity && distance(fract(at), 0.2 + 0.6 * place) < 0.4) {
            albedo = mix(albedo, infrared ? vec3(0.25) : frame.hair.rgb, 0.85);
            roughness = 0.8;
        }
    }

    vec3 color = albedo * inIrradiance;
    const vec3 v = normalize(frame.cameraPosition.xyz - inWorld);
    const float alpha = max(roughness * roughness, 0.002);
    const float nv = max(dot(n, v), 1e-4);
    const float f0 = 0.028 * inExtra.y;
    // The highlights of the first lights (VKFACE_SPECULAR_LIGHTS), each read at a constant index: a loop with
    // a uniform trip count costs lavapipe several times as much.
    const int count = int(frame.settings.w);
    if (count > 0) {
        color += specular(frame.lights[0], n, v, nv, alpha, f0);
    }
    if (count > 1) {
        color += specular(frame.lights[1], n, v, nv, alpha, f0);
    }
    color *= inExtra.x; // baked occlusion darkens the inside of the mouth and the eye corners

    color = vec3(1.0) - exp(-color * frame.settings.x);
    if (infrared) {
        color = vec3(dot(color, vec3(0.2126, 0.7152, 0.0722)));
    }
    outColor = vec4(color, 1.0);
}
