// The light list of FrameUniforms, shared by mesh.vert (diffuse, per vertex) and mesh.frag (specular, per
// fragment). GLSL only.
#ifndef VKFACE_RENDERER_LIGHTING_GLSL
#define VKFACE_RENDERER_LIGHTING_GLSL

const float kPi = 3.14159265;

// Direction towards light `light` from `world`, and the radiance arriving there. Without branches: a
// directional light has w = 0, so its position is its direction and it does not fall off.
void lightAt(Light light, vec3 world, out vec3 l, out vec3 radiance) {
    const vec3 d = light.position.xyz - world * light.position.w;
    const float inv2 = 1.0 / max(dot(d, d), 1e-6);
    l = d * sqrt(inv2);
    radiance = light.color.rgb * mix(1.0, inv2, light.position.w);
}

#endif
