// Phong lighting from every light, with distance attenuation where the
// scene has it. Shadows and ambient occlusion come in as arguments: the
// composite pass marches the shadow rays of primary hits and the AO pass
// computed their occlusion; reflected hits compute their own (see
// reflect.comp).
#ifndef SHADE_GLSL
#define SHADE_GLSL

#include "march.glsl"

// Every light fully visible: the visibility without shadows. It lists
// one value per light: a change of MAX_LIGHTS (crates/interface/src/limits.rs)
// must change it too.
#if MAX_LIGHTS != 8
#error "MAX_LIGHTS changed: allVisible() lists 8 lights"
#endif

float[MAX_LIGHTS] allVisible() {
    return float[MAX_LIGHTS](1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0);
}

// visible[i]: visibility of light i (1 where the scene has no shadows).
vec3 shade(vec3 p, vec3 n, vec3 rd, float t, Surface s, float visible[MAX_LIGHTS], float occlusion) {
#if ATTENUATION
    float a = P.attenuation;
#else
    float a = 0.0;
#endif
    float ambient = P.ambient * s.coeffs.x * occlusion;
    float shininess = s.coeffs.w;

    // Ambient (and emission) fade with distance to the eye, direct light
    // with distance to the light (seed report, 2.8).
    vec3 color = s.color * (ambient + s.emission) * exp(-a * t);
    for (uint i = 0u; i < uint(LIGHT_COUNT); i++) {
        float light_dist;
        vec3 l = toLight(i, p, light_dist);
        float diffuse = max(dot(n, l), 0.0);
        if (diffuse <= 0.0) {
            continue;
        }
        float specular = pow(max(dot(reflect(-l, n), -rd), 0.0), shininess);
        float fall = P.lights[i].directional > 0.5 ? 1.0 : exp(-a * light_dist);
        color += (s.color * P.diffuse * s.coeffs.y * diffuse + P.specular * s.coeffs.z * specular) *
                 P.lights[i].color * visible[i] * fall;
    }
    return color;
}

// Where a ray leaves a surface without starting inside the hit tolerance.
vec3 offsetFrom(vec3 p, vec3 n) {
    return p + n * (4.0 * max(P.hit_epsilon, 2.0 * spacingAt(p)));
}

#if SHADOW_MODE > 0
// Visibility of every light from p, marched toward each lit one.
// `exhausted`: whether a shadow ray ran out of steps before its light.
void lightVisibility(vec3 p, vec3 n, out float visible[MAX_LIGHTS], out bool exhausted) {
    visible = allVisible();
    exhausted = false;
    for (uint i = 0u; i < uint(LIGHT_COUNT); i++) {
        float dist;
        vec3 l = toLight(i, p, dist);
        if (dot(n, l) > 0.0) {
            // Leave by a few shadow epsilons too, or a coarse one would
            // find the surface itself at the ray's start.
            float eps = max(max(P.hit_epsilon, P.shadow_epsilon), 2.0 * spacingAt(p));
            visible[i] = shadow(p + n * (4.0 * eps), l, dist, exhausted);
        }
    }
}
#endif

#endif
