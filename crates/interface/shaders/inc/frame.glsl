// What every pass of a frame shares: the bindings of set 0, the G-buffer
// the primary pass fills for the others, and the camera ray of a pixel's
// anti-aliasing sample (pushed as a constant, one dispatch per sample).
#ifndef FRAME_GLSL
#define FRAME_GLSL

// No format qualifier (shaderStorageImageWriteWithoutFormat): the image is
// the renderer's RGBA8 one, or in the viewer a BGRA8 swapchain image that
// the composite pass writes directly.
layout(set = 0, binding = BINDING_OUTPUT) uniform writeonly image2D out_image;
// BINDING_PARAMS: the Params uniform block (params.glsl). The binding
// numbers come from crates/interface/src/bindings.rs, defined for every compile.

// The per-pixel buffers (counts, g-buffer, visibility of lights 0-3 and
// 4-7, occlusion, reflected colour, accumulation, depth), declared from the
// binding table in crates/interface/src/bindings.rs: a new buffer is one entry there.
// The g-buffer holds one vec4 a pixel: the octahedral normal, the glow, the
// distance (-1 for a miss); the ray and the hit point are recomputed from
// the camera rather than stored.
#include <generated/bindings.glsl>

// Counters every frame starts at zero and the host reads back
// (`tally[TALLY_*]`, one per member of marcher-interface's `Tally`, which
// says what each counts; declared in params.glsl, which the map functions
// see first).

// The debug views (DEBUG_VIEW, from `--debug`): the primary pass writes
// what the view shows into the g-buffer's glow slot, the composite pass
// draws it in place of the shaded colour.
#define DEBUG_STEPS 1
#define DEBUG_EXHAUSTED 2
#define DEBUG_NORMALS 3
#define DEBUG_NAN 4

// The push constants `PC`: the anti-aliasing sample and the stretch of the
// tile list (crates/gpu/src/render/tiles.rs) this dispatch covers, one workgroup a
// tile (generated from marcher-interface's `Push`).
#include <generated/push.glsl>

bool pixelOf(out uvec2 pixel, out uint index) {
    uint slot = gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x;
    uint tile = slot < PC.tile_count ? tiles[PC.tile_first + slot] : 0u;
    pixel = uvec2(tile & 0xffffu, tile >> 16) * gl_WorkGroupSize.xy + gl_LocalInvocationID.xy;
    uvec2 extent = uvec2(P.width, P.height);
    index = pixel.y * extent.x + pixel.x;
    // (A poster's last tiles reach past its edge: those pixels are not
    // marched, nor counted.)
    uvec2 whole = pixel + uvec2(P.origin_x, P.origin_y);
    return slot < PC.tile_count && pixel.x < extent.x && pixel.y < extent.y
        && whole.x < P.image_width && whole.y < P.image_height;
}

// Whether this sample's rays are counted in the tally: the first spot of
// each of motion blur's times (with anti-aliasing or a lens, the others
// are the same rays nearly), so what any time shows is counted.
bool countsTally() {
    return PC.sample_index % uint(AA_JITTER) == 0u;
}

// Where this sample's ray starts: the eye, or through a lens (DOF) a point
// of the aperture's disc across the view, the spots on Vogel's spiral
// (the golden angle apart, evenly over the disc for any count).
vec3 cameraOrigin(uint sample_index) {
#if DOF
    uint spot = sample_index % uint(AA_JITTER);
    float r = P.lens_radius * sqrt((float(spot) + 0.5) / float(AA_JITTER));
    float a = float(spot) * 2.3999632;
    return P.eye + r * (cos(a) * P.right + sin(a) * P.up);
#else
    return P.eye;
#endif
}

// The camera ray through this sample of the pixel. Sample 0 is at the
// pixel centre, the rest on the R2 sequence (Roberts 2018), which covers
// the pixel evenly for any count. Through a lens, the ray from the
// sample's origin to where the pinhole ray meets the plane in focus.
vec3 cameraRay(uvec2 pixel, uint sample_index) {
    // A tile's pixel where it is in the whole image, whose size the rays span.
    pixel += uvec2(P.origin_x, P.origin_y);
    uvec2 extent = uvec2(P.image_width, P.image_height);
    // (With motion blur, the samples at each time take the same spots.)
    uint spot = sample_index % uint(AA_JITTER);
    vec2 jitter = spot == 0u
        ? vec2(0.5)
        : fract(vec2(0.5) + float(spot) * vec2(0.7548776662, 0.5698402910));
    // [-1, 1] across the width, y up, square pixels.
    vec2 uv = (2.0 * (vec2(pixel) + jitter) - vec2(extent)) / float(extent.x);
    uv.y = -uv.y;
    vec3 d = normalize(P.forward + P.tan_half_fov * (uv.x * P.right + uv.y * P.up));
#if DOF
    vec3 focused = P.eye + d * (P.focus_distance / dot(d, P.forward));
    return normalize(focused - cameraOrigin(sample_index));
#else
    return d;
#endif
}

// Octahedral unit vectors (Cigolle et al. 2014, "A Survey of Efficient
// Representations for Independent Unit Vectors").
vec2 signNotZero(vec2 v) {
    return vec2(v.x >= 0.0 ? 1.0 : -1.0, v.y >= 0.0 ? 1.0 : -1.0);
}

vec2 octEncode(vec3 n) {
    vec2 e = n.xy / (abs(n.x) + abs(n.y) + abs(n.z));
    return n.z >= 0.0 ? e : (1.0 - abs(e.yx)) * signNotZero(e);
}

vec3 octDecode(vec2 e) {
    vec3 n = vec3(e, 1.0 - abs(e.x) - abs(e.y));
    if (n.z < 0.0) {
        n.xy = (1.0 - abs(n.yx)) * signNotZero(n.xy);
    }
    return normalize(n);
}

// What the primary pass found for a pixel's sample.
struct GPixel {
    vec3 pos;     // the hit point (the ray's end for a miss)
    vec3 normal;  // unit surface normal; 0 for a miss
    vec3 dir;     // unit ray direction
    float t;      // distance along the ray
    float glow;   // glow gathered along the ray
    bool hit;
};

void writeGPixel(uint index, bool hit, float t, vec3 normal, float glow) {
    gbuf[index] = vec4(hit ? octEncode(normal) : vec2(0.0), glow, hit ? t : -1.0);
}

GPixel readGPixel(uvec2 pixel, uint index) {
    vec4 v = gbuf[index];
    GPixel g;
    g.hit = v.w >= 0.0;
    g.t = max(v.w, 0.0);
    g.dir = cameraRay(pixel, PC.sample_index);
    g.pos = cameraOrigin(PC.sample_index) + g.dir * g.t;
    g.normal = g.hit ? octDecode(v.xy) : vec3(0.0);
    g.glow = v.z;
    return g;
}

// Every component finite (finiteValue, params.glsl, tests the bits).
bool finite(vec3 c) {
    return finiteValue(c.x) && finiteValue(c.y) && finiteValue(c.z);
}

// What a ray going along `rd` sees of the sky: the background, or with the
// Sky effect the horizon's colour going to the zenith's overhead (as the
// square root of the height, so the blue deepens fast) and to the ground's
// below, and the sun where its light comes from: a disc with a soft edge and
// a halo.
vec3 skyColour(vec3 rd) {
#if SKY
    float up = rd.y;
    vec3 c = up >= 0.0
        ? mix(P.sky_horizon, P.sky_zenith, sqrt(min(up, 1.0)))
        : mix(P.sky_horizon, P.sky_ground, min(-up * 4.0, 1.0));
    if (P.sun_light >= 0.0) {
        LightParams sun = P.lights[int(P.sun_light)];
        float d = dot(rd, -normalize(sun.position));
        // The disc's edge: from its radius to 80% of it.
        float edge = 1.0 - P.sun_cos;
        // (No disc at all for a sun of no size: smoothstep's edges meet.)
        float disc = edge > 0.0
            ? smoothstep(P.sun_cos - 0.25 * edge, P.sun_cos + 0.2 * edge, d)
            : 0.0;
        float halo = P.sun_glow * pow(max(d, 0.0), 256.0) + 0.25 * P.sun_glow * pow(max(d, 0.0), 8.0);
        c += sun.color * (disc + halo);
    }
    return c;
#else
    return P.background;
#endif
}

// The colour of a ray that meets nothing: the background (the sky), through
// the fog as far as the longest ray.
vec3 missColour(vec3 rd) {
    vec3 c = skyColour(rd);
#if FOG
    c = mix(P.fog_color, c, exp(-P.fog_density * P.max_distance));
#endif
    return c;
}

// Adds a sample's colour to the pixel's (`invalid` 1 where it came out NaN
// or infinite), and after the last sample writes the mean to the image,
// alpha 0 where a sample was invalid, counting the pixel.
void writeSample(uvec2 pixel, uint index, vec3 c, float invalid) {
    vec4 sum = vec4(clamp(c, 0.0, 1.0), invalid);
#if AA_SAMPLES > 1
    // (Only with anti-aliasing: lavapipe runs the code under an `if` for
    // every pixel, whichever way it goes.)
    if (PC.sample_index > 0u) {
        vec4 before = accum[index];
        sum = vec4(before.rgb + sum.rgb, max(before.a, invalid));
    }
    accum[index] = sum;
#endif
    if (PC.sample_index + 1u == uint(AA_SAMPLES)) {
        // (A debug view keeps its colours opaque: the nan view marks them.)
        float alpha = sum.a > 0.5 && DEBUG_VIEW == 0 ? 0.0 : 1.0;
        imageStore(out_image, ivec2(pixel), vec4(sum.rgb / float(AA_SAMPLES), alpha));
        if (sum.a > 0.5) {
            atomicAdd(tally[TALLY_NONFINITE_PIXELS], 1u);
        }
    }
}

// Adds this pass's distance evaluations to the pixel's count.
void countEvals(uint index, bool first) {
#ifdef COUNT_EVALS
    counts[index] = (first ? 0u : counts[index]) + g_evals;
#endif
}

// The unit vector along v and v's length, without squaring v: the squares
// of a vector longer than about 1.8e19 overflow float32 (a light that far
// would have no direction and nothing would be lit).
vec3 unitOf(vec3 v, out float len) {
#if !ROBUST
    // The naive way, squaring (kept for `robust: false`).
    len = length(v);
    return v / len;
#endif
    float m = max(abs(v.x), max(abs(v.y), abs(v.z)));
    if (m == 0.0) {
        len = 0.0;
        return vec3(0.0, 1.0, 0.0);
    }
    vec3 u = v / m;
    float l = length(u);
    len = m * l;
    return u / l;
}

// The direction to light i from p, and how far it is.
vec3 toLight(uint i, vec3 p, out float dist) {
    LightParams light = P.lights[i];
    if (light.directional > 0.5) {
        float unused;
        dist = P.max_distance;
        return -unitOf(light.position, unused);
    }
    return unitOf(light.position - p, dist);
}

#endif
