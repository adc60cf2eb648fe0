// Signed distance functions and domain operators.
//
// Naming (after hg_sdf): sdX(p, ...) distance functions taking the point
// first; pX(inout p, ...) domain operators that rewrite the point; opX(a, b)
// combinations of distances.
//
// Invariant: every sdX returns the true distance to its surface or a lower
// bound of it (Lipschitz constant at most 1), never an overestimate, so a
// sphere tracer that steps by it cannot pass through a surface.
#ifndef SDF_GLSL
#define SDF_GLSL

// Exact. https://iquilezles.org/articles/distfunctions/
float sdBox(vec3 p, vec3 half_size) {
    vec3 q = abs(p) - half_size;
    return length(max(q, 0.0)) + min(max(q.x, max(q.y, q.z)), 0.0);
}

// Exact: a horizontal plane at height h, solid below.
float sdPlaneY(vec3 p, float h) {
    return p.y - h;
}

// Menger sponge of the given half size, carved `iterations` times.
// Returns (distance, level): level 0 is the outer box surface, level k the
// cavity carved by iteration k. A bound, exact outside the bounding box.
// https://iquilezles.org/articles/menger/
vec2 sdMenger(vec3 p, float half_size, int iterations) {
    p /= half_size;
    float d = sdBox(p, vec3(1.0));
    float level = 0.0;
    float s = 1.0;
    for (int i = 0; i < iterations; i++) {
        vec3 a = mod(p * s, 2.0) - 1.0;
        s *= 3.0;
        vec3 r = abs(1.0 - 3.0 * abs(a));
        float da = max(r.x, r.y);
        float db = max(r.y, r.z);
        float dc = max(r.z, r.x);
        // The cross of three square bars, scaled back to the sponge's frame.
        float c = (min(da, min(db, dc)) - 1.0) / s;
        if (c > d) {
            d = c;
            level = float(i + 1);
        }
    }
    return vec2(d * half_size, level);
}

// Bounded repetition: copies of the domain at period * k for integer k in
// [-limit, limit] on each axis (a period of 0 leaves that axis alone).
// Exact for shapes that stay inside their cell.
// https://iquilezles.org/articles/sdfrepetition/
void pRepeatBounded(inout vec3 p, vec3 period, vec3 limit) {
    vec3 safe = max(period, vec3(1e-30));
    vec3 cell = clamp(round(p / safe), -limit, limit);
    p -= period * cell;
}

#endif
