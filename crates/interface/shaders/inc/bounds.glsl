// Where a ray passes near a top-level region (marcher-interface's blocks::BoundParams,
// scene::regions::Region): the stretch [x, y] of ro + t rd (t >= 0) within
// `margin` of it, y < x where there is none. The scene's code calls one
// per region in sceneSpans (scene::codegen), its kind known there.
#ifndef BOUNDS_GLSL
#define BOUNDS_GLSL

// 1 / rd, a component under 1e-20 taken as 1e-20: computed once a ray for
// all its boxes (three divisions, not six a box).
vec3 inverseDirection(vec3 rd) {
    return 1.0 / vec3(abs(rd.x) < 1e-20 ? 1e-20 : rd.x,
                      abs(rd.y) < 1e-20 ? 1e-20 : rd.y,
                      abs(rd.z) < 1e-20 ? 1e-20 : rd.z);
}

// A box from b.lo to b.hi: where the slabs overlap (inv: inverseDirection
// of the ray's direction).
vec2 boxSpan(BoundParams b, vec3 ro, vec3 inv, float margin) {
    vec3 t0 = (b.lo.xyz - margin - ro) * inv;
    vec3 t1 = (b.hi.xyz + margin - ro) * inv;
    vec3 near = min(t0, t1);
    vec3 far = max(t0, t1);
    return vec2(max(max(near.x, near.y), max(near.z, 0.0)), min(far.x, min(far.y, far.z)));
}

// Whether the ray starts outside the half-space dot(p, b.lo.xyz) <= b.hi.x
// (on its surface or above) and moves away from it: then it never comes
// nearer to anything within it. A shadow or reflection ray leaving the
// ground is the common case: marched, it would creep up from the floor in
// steps as small as its height (about 6 evaluations a pixel on the seed's
// floor) to learn that the floor does not shadow itself.
bool leavesHalfSpace(BoundParams b, vec3 ro, vec3 rd) {
    return dot(rd, b.lo.xyz) > 0.0 && dot(ro, b.lo.xyz) >= b.hi.x;
}

// The half-space dot(p, b.lo.xyz) <= b.hi.x: where the plane's distance is
// at most the margin (and the plane's slack, b.hi.z: how far float32's
// rounding of its frame can have put it from the scene's own, which far
// from the origin and tilted is more than a hit tolerance); nothing where
// `drop_left` and the ray leaves it.
vec2 halfSpaceSpan(BoundParams b, vec3 ro, vec3 rd, float margin, bool drop_left) {
    if (drop_left && leavesHalfSpace(b, ro, rd)) {
        return vec2(1.0, 0.0);
    }
    float a = dot(ro, b.lo.xyz) - b.hi.x - margin - b.hi.z;
    float s = dot(rd, b.lo.xyz);
    if (abs(s) < 1e-20) {
        return a <= 0.0 ? vec2(0.0, FAR) : vec2(1.0, 0.0);
    }
    float t = -a / s;
    return s < 0.0 ? vec2(max(t, 0.0), FAR) : vec2(0.0, t);
}

// The margin a half-space's stretch starts at for a camera or reflection
// ray: about `inner` (the march's, under its hit tolerance) where the
// region is an exact plane (no rounding, shell or blend above it: hi.y, its growth,
// is 0) that gathers no glow, else `margin`. Outside every other region
// nothing but that plane is near, and its distance there is exact: the
// first step from a point `inner` above it is a hit where sphere tracing
// would have crept down to it (ln 2 / sin(angle) steps from the margin,
// 2 to 8 on the seed's floor).
float halfSpaceMargin(BoundParams b, float margin, float inner) {
    // Less twice its slack, which halfSpaceSpan adds once: the ray starts
    // between `inner` and 2 slack under it above the scene's plane (and
    // never under the plane, where the slack is the larger).
    return inner >= 0.0 && b.hi.y == 0.0 && b.hi.w == 0.0 ? max(inner - 2.0 * b.hi.z, 0.0)
                                                          : margin;
}

// Whether p is within `reach` of an exact plane's region (as above) and
// farther than `reach` from every other region: the distance about p is
// then the plane's alone, and its gradient the plane's normal, `n`. Each
// region's test, in sceneAlonePlane (scene::codegen), adds to `alone`: -1
// once p is near anything else, else the count of planes p is near.
void nearBox(BoundParams b, vec3 p, float reach, inout int alone) {
    vec3 q = max(max(b.lo.xyz - p, p - b.hi.xyz), vec3(0.0));
    if (dot(q, q) <= reach * reach) {
        alone = -1;
    }
}

void nearHalfSpace(BoundParams b, vec3 p, float reach, inout int alone, inout vec3 n) {
    float a = dot(p, b.lo.xyz) - b.hi.x;
    if (alone < 0 || a > reach + b.hi.z) {
        return;
    }
    // Deep inside (not at its surface), or not an exact plane: not alone.
    if (a < -reach - b.hi.z || b.hi.y != 0.0) {
        alone = -1;
        return;
    }
    alone += 1;
    n = b.lo.xyz;
}

// The least distance / t over 0 < t <= len from a ray leaving the
// half-space to it (FAR where the ray does not leave it): its distance
// grows as a + t s, so the least is at the far end, a / len + s. A soft
// shadow's penumbra from the half-spaces the ray was not marched through.
float leftPenumbra(BoundParams b, vec3 ro, vec3 rd, float len) {
    if (!leavesHalfSpace(b, ro, rd)) {
        return FAR;
    }
    return (dot(ro, b.lo.xyz) - b.hi.x) / len + dot(rd, b.lo.xyz);
}

#endif
