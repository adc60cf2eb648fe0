// Phong lighting with shadows and distance attenuation. Needs map() and
// material(mat) from the scene, and march.glsl.
#ifndef SHADE_GLSL
#define SHADE_GLSL

#include "march.glsl"

vec3 shade(vec3 p, vec3 rd, float t, float mat) {
    float eps = P.march.x;
    vec3 n = estimateNormal(p, eps);
    vec3 to_light = P.light_pos.xyz - p;
    float light_dist = length(to_light);
    vec3 l = to_light / light_dist;

    float diffuse = max(dot(n, l), 0.0);
    float specular = 0.0;
    if (diffuse > 0.0) {
        specular = pow(max(dot(reflect(-l, n), -rd), 0.0), P.phong.w);
    }

    float shadow = 1.0;
    if (P.flags.x != 0u && diffuse > 0.0) {
        // Leave the surface by a few epsilons so the shadow ray does not
        // start inside the hit tolerance and shadow its own origin.
        shadow = softShadow(p + n * (4.0 * eps), l, light_dist, P.shadow.x);
    }

    // Ambient fades with distance to the eye, direct light with distance to
    // the light (seed report, 2.8).
    float a = P.flags.y != 0u ? P.march.w : 0.0;
    float eye_att = exp(-a * t);
    float light_att = exp(-a * light_dist);

    vec4 m = material(mat);
    vec3 base = m.rgb;
    vec3 color = base * (P.phong.x + m.a) * eye_att;
    color += (base * P.phong.y * diffuse + P.phong.z * specular) * P.light_color.rgb * shadow * light_att;
    return color;
}

#endif
