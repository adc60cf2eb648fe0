// Sphere tracing and the marches built on it. Needs map(p) returning
// (distance, material, distance to glowing surfaces).
#ifndef MARCH_GLSL
#define MARCH_GLSL

#include "params.glsl"

struct March {
    float t;      // distance along the ray
    float mat;    // material at the hit
    float glow;   // glow gathered along the ray
    bool hit;
};

// Marches from ro along unit rd. A hit is a step whose distance falls below
// the hit epsilon; running out of steps or ray length is a miss.
//
// Glow integrates a density (1 - d/R)^2 over path length while the ray is
// within R of a glowing surface, divided by R so that the radius sets the
// halo's width and the intensity its brightness. Integrating over length
// (rather than counting steps) makes it converge as the epsilon shrinks.
// The gain makes intensity 1 match the seed's halo (measured on its frame).
const float GLOW_GAIN = 0.3;

March march(vec3 ro, vec3 rd) {
    float eps = P.march.x;
    float max_t = P.march.y;
    float radius = P.march.z;
    March m = March(0.0, -1.0, 0.0, false);
    for (uint i = 0u; i < P.counts.x; i++) {
        vec3 s = map(ro + rd * m.t);
        if (P.flags.z != 0u && s.z < radius) {
            float w = 1.0 - s.z / radius;
            m.glow += GLOW_GAIN * w * w * s.x / radius;
        }
        if (s.x < eps) {
            m.hit = true;
            m.mat = s.y;
            break;
        }
        m.t += s.x;
        if (m.t > max_t) {
            break;
        }
    }
    return m;
}

// Tetrahedral gradient estimate (four map evaluations).
// https://iquilezles.org/articles/normalsSDF/
vec3 estimateNormal(vec3 p, float h) {
    const vec2 k = vec2(1.0, -1.0);
    return normalize(k.xyy * map(p + k.xyy * h).x + k.yyx * map(p + k.yyx * h).x +
                     k.yxy * map(p + k.yxy * h).x + k.xxx * map(p + k.xxx * h).x);
}

// Soft shadow toward a point light `max_t` away: the smallest k * d / t along
// the shadow ray (the seed's penumbra estimate), 0 where it hits something.
// https://iquilezles.org/articles/rmshadows/
float softShadow(vec3 ro, vec3 rd, float max_t, float k) {
    float eps = P.march.x;
    float res = 1.0;
    float t = 0.0;
    for (uint i = 0u; i < P.counts.y && t < max_t; i++) {
        float d = map(ro + rd * t).x;
        if (d < eps) {
            return 0.0;
        }
        if (t > 0.0) {
            res = min(res, k * d / t);
        }
        t += d;
    }
    return clamp(res, 0.0, 1.0);
}

#endif
