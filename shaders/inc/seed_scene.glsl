// The seed scene: three Menger sponges by bounded repetition along X over a
// ground plane. Scene files replace this with generated code.
#ifndef SEED_SCENE_GLSL
#define SEED_SCENE_GLSL

#include "sdf.glsl"

const float MAT_PLANE = 0.0;
const float MAT_SPONGE = 1.0; // + carving level (0..3)
const float SPONGE_EMISSION = 1.0;
const float SPONGE_ITERATIONS = 3.0;

// Returns (distance, material, distance to glowing surfaces).
vec3 map(vec3 p) {
    float plane = sdPlaneY(p, -3.0);
    vec3 q = p;
    pRepeatBounded(q, vec3(6.0, 0.0, 0.0), vec3(1.0, 0.0, 0.0));
    vec2 sponge = sdMenger(q, 1.0, int(SPONGE_ITERATIONS));
    if (plane < sponge.x) {
        return vec3(plane, MAT_PLANE, sponge.x);
    }
    return vec3(sponge.x, MAT_SPONGE + sponge.y, sponge.x);
}

bool glows(float mat) {
    return mat >= MAT_SPONGE;
}

// The seed's colouring: the outer surface red, each deeper carving level
// bluer (Figure 4 of the seed report); the plane white.
// rgb: albedo; a: emission, the share of the albedo the surface gives off
// by itself. The seed adds the sponges' material colour to the Phong terms
// (report, 3.4.4), which is what keeps their unlit faces red in Figure 4.
vec4 material(float mat) {
    if (mat < MAT_SPONGE) {
        return vec4(1.0, 1.0, 1.0, 0.0);
    }
    float level = mat - MAT_SPONGE;
    // Cavities: the largest (level 1) blue-purple, the finest dark red,
    // fitted to the seed's own frame at t = 1.
    vec3 color = level < 0.5 ? vec3(1.0, 0.0, 0.0)
                             : vec3(0.6, 0.0, 0.9 * (SPONGE_ITERATIONS - level) / SPONGE_ITERATIONS);
    return vec4(color, SPONGE_EMISSION);
}

#endif
