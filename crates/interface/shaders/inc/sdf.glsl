// Signed distance functions, domain operators and combinations.
//
// Naming (after hg_sdf): sdX(p, ...) distance functions taking the point
// first; pX(inout p, ...) domain operators that rewrite the point; opX(a, b)
// combinations of distances.
//
// Invariant: every function here returns the true distance to its surface or
// a lower bound of it (Lipschitz constant at most 1), never an overestimate,
// so a sphere tracer that steps by it cannot pass through a surface.
// Exact: sphere, box, round box, box frame, plane, torus, capped torus,
// cylinder, capped cylinder, capsule, cone, octahedron, hex prism.
// Bounds only: ellipsoid, Menger sponge (exact outside its box), Mandelbulb
// (a distance estimate, scaled to stay under the distance), and every
// intersection, subtraction and smooth combination.
// Formulas from https://iquilezles.org/articles/distfunctions/ unless noted.
#ifndef SDF_GLSL
#define SDF_GLSL

float dot2(vec2 v) { return dot(v, v); }
float dot2(vec3 v) { return dot(v, v); }

float sdSphere(vec3 p, float r) {
    return length(p) - r;
}

// b: half extents.
float sdBox(vec3 p, vec3 b) {
    vec3 q = abs(p) - b;
    return length(max(q, 0.0)) + min(max(q.x, max(q.y, q.z)), 0.0);
}

// b: half extents including the rounding r.
float sdRoundBox(vec3 p, vec3 b, float r) {
    vec3 q = abs(p) - b + r;
    return length(max(q, 0.0)) + min(max(q.x, max(q.y, q.z)), 0.0) - r;
}

// The edges of a box of half extents b, bars of half thickness e.
float sdBoxFrame(vec3 p, vec3 b, float e) {
    p = abs(p) - b;
    vec3 q = abs(p + e) - e;
    return min(min(
        length(max(vec3(p.x, q.y, q.z), 0.0)) + min(max(p.x, max(q.y, q.z)), 0.0),
        length(max(vec3(q.x, p.y, q.z), 0.0)) + min(max(q.x, max(p.y, q.z)), 0.0)),
        length(max(vec3(q.x, q.y, p.z), 0.0)) + min(max(q.x, max(q.y, p.z)), 0.0));
}

// n: unit normal; the surface lies `offset` along it.
float sdPlane(vec3 p, vec3 n, float offset) {
    return dot(p, n) - offset;
}

// In the XZ plane: t.x major radius, t.y tube radius.
float sdTorus(vec3 p, vec2 t) {
    vec2 q = vec2(length(p.xz) - t.x, p.y);
    return length(q) - t.y;
}

// sc: (sin, cos) of the half aperture, measured from +Y.
float sdCappedTorus(vec3 p, vec2 sc, float ra, float rb) {
    p.x = abs(p.x);
    float k = (sc.y * p.x > sc.x * p.y) ? dot(p.xy, sc) : length(p.xy);
    return sqrt(max(dot(p, p) + ra * ra - 2.0 * ra * k, 0.0)) - rb;
}

// Infinite, along Y.
float sdCylinder(vec3 p, float r) {
    return length(p.xz) - r;
}

// Along Y, h the half length.
float sdCappedCylinder(vec3 p, float r, float h) {
    vec2 d = abs(vec2(length(p.xz), p.y)) - vec2(r, h);
    return min(max(d.x, d.y), 0.0) + length(max(d, 0.0));
}

float sdCapsule(vec3 p, vec3 a, vec3 b, float r) {
    vec3 pa = p - a;
    vec3 ba = b - a;
    float h = clamp(dot(pa, ba) / max(dot(ba, ba), 1e-30), 0.0, 1.0);
    return length(pa - ba * h) - r;
}

// A capped cone along Y: radius r1 at -h, r2 at +h.
float sdCone(vec3 p, float r1, float r2, float h) {
    vec2 q = vec2(length(p.xz), p.y);
    vec2 k1 = vec2(r2, h);
    vec2 k2 = vec2(r2 - r1, 2.0 * h);
    vec2 ca = vec2(q.x - min(q.x, (q.y < 0.0) ? r1 : r2), abs(q.y) - h);
    vec2 cb = q - k1 + k2 * clamp(dot(k1 - q, k2) / dot2(k2), 0.0, 1.0);
    float s = (cb.x < 0.0 && ca.y < 0.0) ? -1.0 : 1.0;
    return s * sqrt(min(dot2(ca), dot2(cb)));
}

// s: distance from the centre to each vertex.
float sdOctahedron(vec3 p, float s) {
    p = abs(p);
    float m = p.x + p.y + p.z - s;
    vec3 q;
    if (3.0 * p.x < m) {
        q = p.xyz;
    } else if (3.0 * p.y < m) {
        q = p.yzx;
    } else if (3.0 * p.z < m) {
        q = p.zxy;
    } else {
        return m * 0.57735027;
    }
    float k = clamp(0.5 * (q.z - q.y + s), 0.0, s);
    return length(vec3(q.x, q.y - s + k, q.z - k));
}

// Along Z: h.x the distance from the axis to a side, h.y the half length.
float sdHexPrism(vec3 p, vec2 h) {
    const vec3 k = vec3(-0.8660254, 0.5, 0.57735);
    p = abs(p);
    p.xy -= 2.0 * min(dot(k.xy, p.xy), 0.0) * k.xy;
    vec2 d = vec2(length(p.xy - vec2(clamp(p.x, -k.z * h.x, k.z * h.x), h.x)) * sign(p.y - h.x),
                  p.z - h.y);
    return min(max(d.x, d.y), 0.0) + length(max(d, 0.0));
}

// A bound. Outside: Quilez's k0 (k0 - 1) / k1. Inside: (k0 - 1) min(r),
// which a convexity argument shows never exceeds the depth.
float sdEllipsoid(vec3 p, vec3 r) {
    float k0 = length(p / r);
    if (k0 < 1.0) {
        return (k0 - 1.0) * min(r.x, min(r.y, r.z));
    }
    float k1 = length(p / (r * r));
    return k0 * (k0 - 1.0) / k1;
}

// Menger sponge of half size `s`, carved `iterations` times. Returns
// (distance, level): level 0 is the outer box surface, level k the cavity
// carved by iteration k. A bound, exact outside the bounding box.
// https://iquilezles.org/articles/menger/
vec2 sdMenger(vec3 p, float s, int iterations) {
    p /= s;
    float d = sdBox(p, vec3(1.0));
    float level = 0.0;
    float scale = 1.0;
    for (int i = 0; i < iterations; i++) {
        vec3 a = mod(p * scale, 2.0) - 1.0;
        scale *= 3.0;
        vec3 r = abs(1.0 - 3.0 * abs(a));
        float da = max(r.x, r.y);
        float db = max(r.y, r.z);
        float dc = max(r.z, r.x);
        // The cross of three square bars, scaled back to the sponge's frame.
        float c = (min(da, min(db, dc)) - 1.0) / scale;
        if (c > d) {
            d = c;
            level = float(i + 1);
        }
    }
    return vec2(d * s, level);
}

// Mandelbulb distance estimate 0.5 log(r) r / dr, times a safety factor so
// that it stays under the true distance near the surface's fine detail.
// Outside the set only: inside, the estimate is no distance (the march never
// goes there, as it stops at the surface).
// Returns (distance, orbit trap: the smallest |z| reached, for colouring).
// https://iquilezles.org/articles/mandelbulb/
vec2 sdMandelbulb(vec3 p, float power, int iterations) {
    // Outside its bounding sphere the bulb is at least this far away.
    float bound = length(p) - 1.25;
    if (bound > 0.5) {
        return vec2(bound, 1.0);
    }
    vec3 z = p;
    float dr = 1.0;
    float r = length(z);
    float trap = r;
    for (int i = 0; i < iterations; i++) {
        if (r > 2.0) {
            break;
        }
        float theta = acos(clamp(z.y / max(r, 1e-20), -1.0, 1.0)) * power;
        float phi = atan(z.x, z.z) * power;
        dr = pow(r, power - 1.0) * power * dr + 1.0;
        float zr = pow(r, power);
        z = zr * vec3(sin(theta) * sin(phi), cos(theta), sin(theta) * cos(phi)) + p;
        r = length(z);
        trap = min(trap, r);
    }
    float de = 0.5 * log(max(r, 1e-20)) * r / dr;
    // Both are lower bounds outside, so their maximum is too; it also
    // joins the bounding sphere's value without a jump.
    return vec2(max(bound, 0.5 * de), trap);
}

// ---- domain operators

// Infinite repetition on each axis with a non-zero period.
// Exact for shapes symmetric within their cell.
// https://iquilezles.org/articles/sdfrepetition/
void pRepeat(inout vec3 p, vec3 period) {
    vec3 safe = max(period, vec3(1e-30));
    vec3 q = p - period * round(p / safe);
    p = mix(p, q, step(1e-30, period));
}

// The cell of p in a repetition (0 on axes with a period of 0).
vec3 repeatCell(vec3 p, vec3 period) {
    vec3 safe = max(period, vec3(1e-30));
    return round(p / safe) * step(1e-30, period);
}

// A hash of the cell `c` (a repetition's integer index), the same for the
// cell wherever it is evaluated from; `salt` keeps the uses apart (0 for
// Pick, 1 for PerCell colours, 2 for CellScale), so that a cell's shape,
// colour and size do not follow one another. Multiply, xor, shift: the
// constants are crates/scene/src/codegen.rs's `cell_hash`, which tests compare
// with.
uint cellHash(vec3 c, uint salt) {
    uvec3 q = uvec3(ivec3(c) + ivec3(32768));
    uint h = q.x * 1597334677u ^ q.y * 3812015801u ^ q.z * 2798796415u ^ salt * 2654435769u;
    h = (h ^ (h >> 15)) * 2246822519u;
    h ^= h >> 13;
    return h;
}

// Which of `count` choices the cell takes (Pick).
int cellPick(vec3 c, int count) {
    return int(cellHash(c, 0u) % uint(count));
}

// A value in [0, 1) for the cell (CellScale).
float cellValue(vec3 c, uint salt) {
    return float(cellHash(c, salt) >> 8) * (1.0 / 16777216.0);
}

// Copies at period * k for integer k in [-limit, limit] on each axis (a
// period of 0 leaves that axis alone). Exact for shapes inside their cell.
void pRepeatBounded(inout vec3 p, vec3 period, vec3 limit) {
    vec3 safe = max(period, vec3(1e-30));
    vec3 cell = clamp(round(p / safe), -limit, limit);
    p -= period * cell;
}

// `count` copies around the Y axis, the first centred on +X.
// ---- 2D profiles, for revolution and extrusion (exact)

float sdRect(vec2 p, vec2 b) {
    vec2 d = abs(p) - b;
    return length(max(d, 0.0)) + min(max(d.x, d.y), 0.0);
}

// A rectangle of half extents b, its corners rounded by r inside it.
float sdRoundRect(vec2 p, vec2 b, float r) {
    vec2 d = abs(p) - b + r;
    return length(max(d, 0.0)) + min(max(d.x, d.y), 0.0) - r;
}

// The same in any plane: q = (a, b), the wedge about +a.
void pPolar2(inout vec2 q, float count) {
    float angle = 6.28318530718 / count;
    float a = atan(q.y, q.x) + angle * 0.5;
    a = mod(a, angle) - angle * 0.5;
    q = vec2(cos(a), sin(a)) * length(q);
}

void pPolar(inout vec3 p, float count) {
    float angle = 6.28318530718 / count;
    float a = atan(p.z, p.x) + angle * 0.5;
    a = mod(a, angle) - angle * 0.5;
    p.xz = vec2(cos(a), sin(a)) * length(p.xz);
}

// ---- combinations (with `k` a blend radius)
// https://iquilezles.org/articles/smin/

// Returns (distance, weight of a).
vec2 opSmoothUnion(float a, float b, float k) {
    float h = clamp(0.5 + 0.5 * (b - a) / k, 0.0, 1.0);
    return vec2(mix(b, a, h) - k * h * (1.0 - h), h);
}

vec2 opSmoothIntersection(float a, float b, float k) {
    float h = clamp(0.5 - 0.5 * (b - a) / k, 0.0, 1.0);
    return vec2(mix(b, a, h) + k * h * (1.0 - h), h);
}

// a minus b. Returns (distance, weight of a).
vec2 opSmoothSubtraction(float a, float b, float k) {
    float h = clamp(0.5 - 0.5 * (b + a) / k, 0.0, 1.0);
    return vec2(mix(a, -b, h) + k * h * (1.0 - h), 1.0 - h);
}

// Twist and Bend turn each slice of their child about an axis by an angle
// that grows along it (codegen): outside the cylinder of radius `reach`
// about that axis, which holds the child, the point is projected onto it
// first. The coordinates across the axis, projected where outside, and in
// z how far outside.
vec3 ontoCylinder(vec2 across, float reach) {
    float r = length(across);
    float outside = max(r - reach, 0.0);
    return vec3(outside > 0.0 ? across * (reach / r) : across, outside);
}

// Twist about Y: the point in the untwisted child's frame, the slice at
// height y turned back by rate * y radians (right-handed, as Rotate); w
// how far outside the cylinder.
vec4 opTwist(vec3 p, float rate, float reach) {
    vec3 c = ontoCylinder(p.xz, reach);
    float a = -rate * p.y;
    float co = cos(a);
    float si = sin(a);
    return vec4(co * c.x + si * c.y, p.y, -si * c.x + co * c.y, c.z);
}

// Bend in the XY plane: the slice at x (of the point projected onto the
// cylinder about Z) turned back by rate * x radians about Z.
vec4 opBend(vec3 p, float rate, float reach) {
    vec3 c = ontoCylinder(p.xy, reach);
    float a = -rate * c.x;
    float co = cos(a);
    float si = sin(a);
    return vec4(co * c.x - si * c.y, si * c.x + co * c.y, p.z, c.z);
}

// The turned child's distance from its d (already divided by the turn's
// stretch) at the projected point, `outside` the cylinder: the projection
// onto a convex cylinder leaves a point at least as far from everything in
// it, in a direction square to the rest, so the two add as squares.
float turnedDistance(float d, float outside) {
    return outside > 0.0 ? length(vec2(outside, max(d, 0.0))) : d;
}

// A smooth value noise in [-1, 1], lattice 1 apart: a hash at each corner,
// blended by smoothstep. Along an axis it changes at most 1.5 (smoothstep's
// steepest) times the largest step between corners (2): its gradient is at
// most 3 sqrt(3) long (codegen: Displace divides by this).
float cornerValue(ivec3 c) {
    uvec3 v = uvec3(c) * uvec3(1597334673u, 3812015801u, 2798796415u);
    uint h = (v.x ^ v.y ^ v.z) * 1597334677u;
    h ^= h >> 16;
    h *= 2246822519u;
    h ^= h >> 13;
    return float(h >> 8) / 8388607.5 - 1.0;
}

float valueNoise(vec3 x) {
    vec3 i = floor(x);
    vec3 f = x - i;
    vec3 u = f * f * (3.0 - 2.0 * f);
    ivec3 c = ivec3(i);
    float x00 = mix(cornerValue(c), cornerValue(c + ivec3(1, 0, 0)), u.x);
    float x10 = mix(cornerValue(c + ivec3(0, 1, 0)), cornerValue(c + ivec3(1, 1, 0)), u.x);
    float x01 = mix(cornerValue(c + ivec3(0, 0, 1)), cornerValue(c + ivec3(1, 0, 1)), u.x);
    float x11 = mix(cornerValue(c + ivec3(0, 1, 1)), cornerValue(c + ivec3(1, 1, 1)), u.x);
    return mix(mix(x00, x10, u.y), mix(x01, x11, u.y), u.z);
}

#endif
