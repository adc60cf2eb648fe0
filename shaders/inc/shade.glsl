// Phong lighting from every light, with shadows, ambient occlusion and
// distance attenuation where the scene has them.
#ifndef SHADE_GLSL
#define SHADE_GLSL

#include "march.glsl"

vec3 shade(vec3 p, vec3 n, vec3 rd, float t, Surface s) {
    float eps = P.march.x;
#if ATTENUATION
    float a = P.effects.y;
#else
    float a = 0.0;
#endif
    float ambient = P.phong.x * s.coeffs.x;
#if AO_SAMPLES > 0
    ambient *= ambientOcclusion(p, n);
#endif
    float shininess = s.coeffs.w > 0.0 ? s.coeffs.w : P.phong.w;

    // Ambient (and emission) fade with distance to the eye, direct light
    // with distance to the light (seed report, 2.8).
    vec3 color = s.color * (ambient + s.emission) * exp(-a * t);
    for (uint i = 0u; i < P.counts2.x; i++) {
        LightParams light = P.lights[i];
        vec3 l;
        float light_dist;
        if (light.pos.w > 0.5) {
            l = -normalize(light.pos.xyz);
            light_dist = P.march.y;
        } else {
            vec3 to_light = light.pos.xyz - p;
            light_dist = length(to_light);
            l = to_light / light_dist;
        }
        float diffuse = max(dot(n, l), 0.0);
        if (diffuse <= 0.0) {
            continue;
        }
        float specular = pow(max(dot(reflect(-l, n), -rd), 0.0), shininess);
        float visible = 1.0;
#if SHADOW_MODE > 0
        // Leave the surface by a few epsilons so the shadow ray does not
        // start inside the hit tolerance and shadow its own origin.
        visible = shadow(p + n * (4.0 * eps), l, light_dist);
#endif
        float fall = light.pos.w > 0.5 ? 1.0 : exp(-a * light_dist);
        color += (s.color * P.phong.y * s.coeffs.y * diffuse + P.phong.z * s.coeffs.z * specular) *
                 light.color.rgb * visible * fall;
    }
    return color;
}

#endif
