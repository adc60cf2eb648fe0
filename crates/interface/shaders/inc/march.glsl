// Sphere tracing and the marches built on it. Needs the scene's mapD(p)
// (distance) and mapDG(p) (distance, distance to glowing surfaces).
#ifndef MARCH_GLSL
#define MARCH_GLSL

struct March {
    float t;        // distance along the ray
    float glow;     // glow gathered along the ray
    bool hit;
    bool exhausted; // it ran out of steps before its length
    uint steps;     // distance evaluations it took
};

// The spacing of float32 values around p (2^-23 of its largest
// coordinate): no tolerance or offset below a few of these means anything
// there. Near the origin it is far below any epsilon; at 1e5 it is 0.008,
// where a hit epsilon of 0.001 or a normal's offset of 0.001 would be lost
// in rounding (a shadow ray would start inside the surface it leaves).
// The naive march (`robust: false`) has no such floor.
//
// p is in the marching frame (scene::frame: camera-relative far from the
// origin), and a node's own point is p less an offset of up to
// P.anchor_reach: its error is float32's at both.
float spacingAt(vec3 p) {
#if ROBUST
    return (max(abs(p.x), max(abs(p.y), abs(p.z))) + P.anchor_reach) * 1.1920929e-7;
#else
    return 0.0;
#endif
}

#if BOUNDS_COUNT > 0
// Rays cut to the scene's top-level bounds (the fast method: P.bounds,
// scene::regions::Region): each ray is marched from where it first comes
// within `margin` of a region (a glowing one's reach counted too) to where
// it leaves the last; a ray that meets none costs no evaluation. Outside
// every region no surface is nearer than the margin, so no step there
// could hit; the steps between are those of plain sphere tracing. (Also
// jumping the gaps between regions took 9% fewer evaluations on the seed
// and, checked at every step, made lavapipe's shadow pass 70% slower: its
// 8-wide lanes wait for the slowest one anyway.) The scene's
// code has sceneSpans, each region's test written out: a branch on the
// kind read from the uniform block made lavapipe compile the shader anew
// at every dispatch (5-7 ms a frame).

// Where the first stretch starts (FAR where the ray meets none; every
// stretch starts at t >= 0).
float firstEntry(vec2 spans[BOUNDS_COUNT]) {
    float first = FAR;
    for (int i = 0; i < BOUNDS_COUNT; i++) {
        if (spans[i].x <= spans[i].y) {
            first = min(first, spans[i].x);
        }
    }
    return first;
}

// The stretch of the spans' union that holds t or is the first after it:
// its start (t, or FAR where none is left), and its end in `end`.
float nextStretch(vec2 spans[BOUNDS_COUNT], float t, out float end) {
    float start = FAR;
    for (int i = 0; i < BOUNDS_COUNT; i++) {
        if (spans[i].x <= spans[i].y && spans[i].y >= t) {
            start = min(start, max(spans[i].x, t));
        }
    }
    // Where the spans that hold its start end (one overlapping those is
    // joined when the march gets there).
    end = start;
    for (int i = 0; i < BOUNDS_COUNT; i++) {
        if (spans[i].x <= start && spans[i].y >= start) {
            end = max(end, spans[i].y);
        }
    }
    return start;
}

// The end of the last stretch (-1 where the ray meets none).
float lastExit(vec2 spans[BOUNDS_COUNT]) {
    float end = -1.0;
    for (int i = 0; i < BOUNDS_COUNT; i++) {
        if (spans[i].x <= spans[i].y) {
            end = max(end, spans[i].y);
        }
    }
    return end;
}
#endif

// Glow integrates a density (1 - d/R)^2 over path length while the ray is
// within R of a glowing surface, divided by R so that the radius sets the
// halo's width and the intensity its brightness. Integrating over length
// (rather than counting steps) makes it converge as the epsilon shrinks.
// The gain makes intensity 1 match the seed's halo (measured on its frame).
const float GLOW_GAIN = 0.3;

// The relaxed method (RELAX) over-relaxes camera and reflection rays
// (Keinert et al. 2014, "Enhanced Sphere Tracing"): a step longer than the
// distance, kept only where the next point's unbounding sphere still meets
// the last one (together they cover the step, so no surface was passed);
// where they do not, or the point is inside, the march goes back to where
// the plain step would have ended and steps on from there. The step is
// RELAXATION times 2 d / (1 + slope), the slope being how fast the
// distance fell over the last step (for a plane, the longest step whose
// sphere still meets this one: twice the distance along it, the distance
// itself straight at it), at most 1.9 d. Plain steps where the distance
// is under NEAR times the hit tolerance, so that hits land where plain
// sphere tracing's do. Not where a distance is an estimate (RELAX is 0 for
// a Mandelbulb or a Glsl node): on the Mandelbulb seen close
// (hard/warn/close_mandelbulb) it doubled the pixels off the converged
// picture, the steps trusting an estimate twice. Measured (`marcher
// bench`, 320x180): mirrors 146.1 to 136.0 evaluations a pixel, blend 92.1
// to 88.9, infinite 47.1 to 43.0; a fixed 1.6 with no relaxing after the
// first overlap failure, as Keinert's listing, saved less and cost the
// seed 6% more. Not the default: on lavapipe this logic costs about 0.8 ms
// a step over the seed's 640x360 (a plain step there, distance and glow,
// about 1.9 ms), and the primary pass took 8-17% longer with it on the
// seed, mirrors and infinite (320x180), evaluations saved and all.
#define RELAXATION 0.95
#define NEAR 4.0

// Marches from ro along unit rd. A hit is a step whose distance falls below
// the hit epsilon, or below the relative epsilon times the width of a pixel
// at that distance, whichever is larger. Running out of ray length is a
// miss; running out of steps is `exhausted`: a hit where the last distance
// was within two pixel widths of a surface (a grazing ray creeping along
// it: at this pixel, the surface), a miss otherwise (always a miss in the
// naive march).
March march(vec3 ro, vec3 rd) {
    float max_t = P.max_distance;
    // A pixel's width at unit distance.
    float pixel = 2.0 * P.tan_half_fov / float(P.image_width);
    float footprint = P.footprint_epsilon * pixel;
    March m = March(0.0, 0.0, false, false, 0u);
    float last = FAR;
#if BOUNDS_COUNT > 0
    vec2 spans[BOUNDS_COUNT];
    // Within a hit's tolerance of a region, or a glow's radius.
    float margin = 2.0 * max(P.hit_epsilon, footprint * max_t) + 4.0 * spacingAt(ro + rd * max_t);
    // An exact plane's stretch from just under the least hit tolerance
    // above it: the first step there is a hit at the height plain sphere
    // tracing's creeping steps stop at (between (1 - sin(angle)) and 1
    // tolerance), so the point shaded, and a texture's colour there, is
    // the one plain marching finds. (With a relative epsilon plain stops
    // higher, up to a pixel's footprint above: this hit is then nearer the
    // surface than plain's.)
    float inner = 0.99 * max(P.hit_epsilon, spacingAt(ro + rd * max_t));
    sceneSpans(ro, rd, margin, GLOW == 1 ? P.glow_radius : 0.0, inner, spans);
    max_t = min(max_t, lastExit(spans));
    float end;
    m.t = nextStretch(spans, 0.0, end);
#endif
#if BOUNDS_COUNT == 0
    float end = max_t;
#endif
#if RELAX
    float step_taken = 0.0;
#endif
#if GLOW
    // Divided once, not at every step (lavapipe's divisions cost).
    float radius = P.glow_radius;
    float per_radius = 1.0 / radius;
#endif
    // The ray length is tested in the loop's condition, not by a break
    // after the step: a loop bound made of uniforms alone makes lavapipe
    // (Mesa 22.3) compile a new copy of the shader with the value inlined
    // on every dispatch, which costs milliseconds and leaks memory.
    for (uint i = 0u; i < P.max_steps && m.t <= max_t; i++) {
        vec3 p = ro + rd * m.t;
#if GLOW
        vec2 s = mapDG(p);
        if (s.y < radius) {
            float w = 1.0 - s.y * per_radius;
            m.glow += GLOW_GAIN * w * w * s.x * per_radius;
        }
        float d = s.x;
#else
        float d = mapD(p);
#endif
        m.steps++;
#if RELAX
        if (step_taken > last && (d < 0.0 || step_taken > d + last)) {
            // The relaxed step went past what the last sphere vouched for
            // and this one does not cover the rest (or it is inside): back
            // to the plain step's end.
            m.t -= step_taken - last;
            step_taken = last;
            continue;
        }
#endif
        float tolerance = max(max(P.hit_epsilon, footprint * m.t), spacingAt(p));
        if (d < tolerance) {
            m.hit = true;
            break;
        }
#if RELAX
        // How fast the distance falls along the ray, from the last step:
        // were the surface a plane, the next sphere would still meet this
        // one for steps up to 2 d / (1 + slope).
        float slope = step_taken > 0.0 ? clamp((last - d) / step_taken, 0.0, 1.0) : 0.5;
        float omega = clamp(RELAXATION * 2.0 / (1.0 + slope), 1.0, 1.9);
        // Plain steps near a surface, where the hit is taken (so that it
        // lands where plain sphere tracing's would).
        if (d < NEAR * tolerance) {
            omega = 1.0;
        }
#if GLOW
        // Never past where a glow begins (a plain step never is: the glow
        // is gathered a sample a step, and a longer step would pass over
        // part of it).
        omega = min(omega, max(1.0, (s.y - radius) / max(d, 1e-30)));
#endif
#endif
        last = d;
#if RELAX
        // Never relaxed past the stretch's end or the ray's: no check
        // would follow the step there.
        step_taken = m.t + omega * d < min(end, max_t) ? omega * d : d;
        m.t += step_taken;
#else
        m.t += d;
#endif
#if BOUNDS_COUNT > 0
        if (m.t > end) {
            // Past this stretch: on to the next, over a gap no surface
            // comes within the margin of.
            m.t = nextStretch(spans, m.t, end);
#if RELAX
            step_taken = 0.0;
#endif
        }
#endif
    }
    if (!m.hit && m.t <= max_t) {
        m.exhausted = true;
#if ROBUST
        m.hit = last < 2.0 * pixel * m.t;
#endif
    }
    return m;
}

// Gradient estimates. https://iquilezles.org/articles/normalsSDF/
// A gradient that is zero or not finite (a distance flat or NaN around the
// hit) has no direction: the normal then faces the ray (-rd), so the pixel
// is lit as a surface seen head-on instead of coming out NaN. The offset
// is at least two float spacings at p, and with a relative epsilon at
// least that many pixel widths at distance t, so that detail finer than a
// pixel does not speckle the shading.
// The gradient of the distance at p from taps h away, scaled to the
// gradient itself (each estimator sums its taps to a multiple of h).
vec3 gradientAt(vec3 p, float h) {
#if NORMAL_METHOD == 0
    float d = mapD(p);
    return vec3(mapD(p + vec3(h, 0, 0)) - d,
                mapD(p + vec3(0, h, 0)) - d,
                mapD(p + vec3(0, 0, h)) - d) / h;
#elif NORMAL_METHOD == 1
    return vec3(mapD(p + vec3(h, 0, 0)) - mapD(p - vec3(h, 0, 0)),
                mapD(p + vec3(0, h, 0)) - mapD(p - vec3(0, h, 0)),
                mapD(p + vec3(0, 0, h)) - mapD(p - vec3(0, 0, h))) / (2.0 * h);
#else
    const vec2 k = vec2(1.0, -1.0);
    return (k.xyy * mapD(p + k.xyy * h) + k.yyx * mapD(p + k.yyx * h) +
            k.yxy * mapD(p + k.yxy * h) + k.xxx * mapD(p + k.xxx * h)) / (4.0 * h);
#endif
}

// A distance's gradient has unit length. Where the estimate's is below
// half that, the taps straddle a feature thinner than they are apart (an
// onion shell of 1e-6 seen with taps 1e-3 apart: the two sides cancel,
// and the normal would be noise), so the robust march tries again with
// taps ten times closer, down to the float spacing, until the length
// stays (within 10%) from one try to the next.
//
// `stable` says whether the normal holds with taps ten times closer still:
// false where it turns by more than 10 degrees and the gradient grows by a
// third, the mark of taps that straddle a feature and partly cancel (a
// shell thinner than they are apart shades in rings). Detail finer than
// the taps turns the normal too, without the growth (a fractal's: 2.5% of
// the hits on `fractal`, the onion 23%). Only an instrumented build
// (`check`, `profile`: WRITE_DEPTH) looks, uncounted; elsewhere it is true.
vec3 estimateNormal(vec3 p, float h, vec3 rd, float t, out bool stable) {
    float pixel = 2.0 * P.tan_half_fov / float(P.image_width);
    float finest = 2.0 * spacingAt(p);
    h = max(max(h, P.footprint_epsilon * pixel * t), finest);
#if BOUNDS_COUNT > 0
    // Where the only surface near the taps is an exact plane's, its normal
    // is known: no evaluation (the fast method's regions). The taps are up
    // to sqrt(3) h from p (tetrahedral), where the plane's distance is at
    // most that and the hit's; a box farther than 4 h from p is farther
    // than that from every tap, so the taps would have seen the plane alone.
    vec3 plane;
    if (sceneAlonePlane(p, 4.0 * h, plane)) {
        stable = true;
        return plane;
    }
#endif
    // The first try and up to three closer ones in one loop: lavapipe runs
    // a loop's body at least once for every 8 pixels, even where none of
    // them enters it (a separate retry loop cost the seed's primary pass
    // about 3 ms at 640x360, for pixels that seldom need it), and leaves
    // it once all 8 are done.
    vec3 g;
    float before = 0.0;
    for (int i = 0; i < 4; i++) {
        g = gradientAt(p, h);
        float len = length(g);
        // The same length ten times closer: a field whose gradient is
        // short everywhere (a fractal's estimate, halved for safety), not
        // taps that cancel. Closer still would only cost.
        bool settled = i > 0 && abs(len - before) < 0.1 * len;
        before = len;
        if (ROBUST == 0 || len > 0.5 || settled || h <= finest || i == 3) {
            break;
        }
        h = max(0.1 * h, finest);
    }
    float len;
    vec3 n = unitOf(g, len);
    stable = true;
#ifdef WRITE_DEPTH
#ifdef COUNT_EVALS
    uint evals = g_evals;
#endif
    float closer_len;
    vec3 closer = unitOf(gradientAt(p, max(0.1 * h, finest)), closer_len);
    stable = !(finiteValue(len) && len > 0.0 && finiteValue(closer_len) && closer_len > 0.0) ||
             dot(n, closer) > 0.985 || len > 0.75 * closer_len;
#ifdef COUNT_EVALS
    g_evals = evals;
#endif
#endif
    return finiteValue(len) && len > 0.0 ? n : -rd;
}

#if SHADOW_MODE > 0
// Visibility of a light `max_t` away along rd: 0 in shadow, 1 lit, and for
// soft shadows a penumbra estimate in between.
// https://iquilezles.org/articles/rmshadows/
//
// Robust (the default): a creeping ray (a low sun along a floor, its steps
// shrinking with its height) would spend the seed's budget a few units out
// and call everything beyond lit. So hard shadows' steps are over-relaxed (Keinert et al.
// 2014, "Enhanced Sphere Tracing"): 1.9 times the distance while the
// unbounding spheres of two steps still overlap, which holds along a floor
// and almost doubles the reach, and a plain step the moment they do not,
// so no surface is ever stepped over. A ray that still runs out of steps
// before the light, next to geometry (within a tenth of its length), counts
// as blocked: a light enclosed by a solid lights nothing through a budget
// spent on the floor. It is counted (`exhausted` is set). The naive march
// (`robust: false`) has the plain budget: a ray out of steps is lit.
float shadow(vec3 ro, vec3 rd, float max_t, inout bool exhausted) {
    float eps = P.shadow_epsilon;
    float k = P.shadow_k;
    float res = 1.0;
    float t = 0.0;
    float ph = 1e20;
    float last = FAR;
    // Soft estimates sample the distance along the ray as plain steps do
    // (the improved one assumes the last step was the last distance), so
    // only hard shadows are relaxed.
    float omega = SHADOW_MODE == 1 ? 1.9 : 1.0;
    float step_taken = 0.0;
#if BOUNDS_COUNT > 0
    vec2 spans[BOUNDS_COUNT];
    // Within the hit tolerance of a region; for soft shadows, where the
    // penumbra can reach (k d / t < 1 needs d < t / k).
    float margin = 2.0 * max(eps, spacingAt(ro + rd * max_t)) + (SHADOW_MODE >= 2 ? max_t / max(k, 1e-6) : 0.0);
    sceneSpans(ro, rd, margin, 0.0, -1.0, spans);
#if SHADOW_MODE >= 2
    // The half-spaces it leaves (the floor it starts on) are not marched;
    // their share of the penumbra is known without it.
    res = min(res, k * sceneLeftPenumbra(ro, rd, max_t));
#endif
    max_t = min(max_t, lastExit(spans));
    t = min(firstEntry(spans), max_t);
#endif
    for (uint i = 0u; i < P.shadow_steps && t < max_t; i++) {
        vec3 q = ro + rd * t;
        float d = mapD(q);
#if ROBUST
        if (omega > 1.0 && step_taken > abs(d) + last) {
            // The relaxed step overshot what the last distance vouched
            // for: go back and step plainly from here on.
            t -= step_taken - last;
            omega = 1.0;
            step_taken = last;
            continue;
        }
#endif
        if (d < max(eps, spacingAt(q))) {
            return 0.0;
        }
#if SHADOW_MODE == 2
        // The seed's estimate: the smallest k d / t along the ray.
        if (t > 0.0) {
            res = min(res, k * d / t);
        }
#elif SHADOW_MODE == 3
        // Quilez 2018: where the last two spheres' intersection is closest.
        float y = d * d / (2.0 * ph);
        float dd = sqrt(max(d * d - y * y, 0.0));
        if (t - y > 0.0) {
            res = min(res, k * dd / (t - y));
        }
        ph = d;
#endif
        last = d;
#if ROBUST
        // (Never relaxed past the light: no check would follow the step.)
        step_taken = t + omega * d < max_t ? omega * d : d;
        t += step_taken;
#else
        t += d;
#endif
    }
#if ROBUST
    if (t < max_t) {
        exhausted = true;
        if (last < 0.1 * t) {
            return 0.0;
        }
    }
#endif
    return clamp(res, 0.0, 1.0);
}
#endif

#if AO_SAMPLES > 0
// Ambient occlusion from samples along the normal: how much closer the
// scene is than the sample's distance from the surface.
// https://iquilezles.org/articles/nvscene2008/rwwtt.pdf
float ambientOcclusion(vec3 p, vec3 n) {
    float reach = P.ao_distance;
    float occlusion = 0.0;
    float weight = 1.0;
    float total = 0.0;
    for (int i = 1; i <= AO_SAMPLES; i++) {
        float h = reach * float(i) / float(AO_SAMPLES);
        float d = mapD(p + n * h);
        occlusion += weight * max(h - d, 0.0) / h;
        total += weight;
        weight *= 0.75;
    }
    return clamp(1.0 - P.ao_strength * occlusion / total, 0.0, 1.0);
}
#endif

#endif
