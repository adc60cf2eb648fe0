// Frame parameters, one uniform block shared by every pass. Everything here
// changes without a recompile; what changes code is a #define from the
// scene's generated code. Mirrors `render::params::Params` (std140); a test
// compares the two member by member.
#ifndef PARAMS_GLSL
#define PARAMS_GLSL

// MAX_LIGHTS, MAX_MATERIALS and MAX_LEVEL_COLORS come from src/limits.rs,
// defined for every compile.

struct LightParams {
    vec3 position;     // a point light's position, or a directional light's direction of travel
    float directional; // 1: directional, 0: point
    vec3 color;        // colour times intensity
    float unused;
};

struct MaterialParams {
    vec3 color;
    float emission;
    vec3 second_color; // a texture's
    float reflectivity;
    float ambient;     // multipliers of the scene's lighting terms
    float diffuse;
    float specular;
    float shininess;   // the material's, or the scene's
    float texture_scale;
    float glows;       // 1 where the Glow effect gathers around it
    float level_count; // fractal-level colours used
    float unused;
    vec4 levels[MAX_LEVEL_COLORS];
};

// A top-level region a ray is cut to (render::params::BoundParams): a box
// from lo to hi (lo.w 0), or the half-space dot(p, lo.xyz) <= hi.x (lo.w
// 1); hi.w 1 where a glowing material reaches it.
struct BoundParams {
    vec4 lo;
    vec4 hi;
};

// Rows of 16 bytes: a vec3 and a scalar, or four scalars.
layout(std140, set = 0, binding = BINDING_PARAMS) uniform Params {
    vec3 eye;              // in the marching frame: the origin when camera-relative
    float tan_half_fov;    // tan(horizontal field of view / 2)
    vec3 right;            // unit vectors of the view
    float time;            // seconds
    vec3 up;
    float hit_epsilon;
    vec3 forward;
    float max_distance;    // the longest ray marched
    float ambient;         // the scene's lighting terms
    float diffuse;
    float specular;
    float shininess;       // for shapes without a material
    vec3 glow_color;
    float glow_intensity;
    vec3 background;
    float glow_radius;
    float normal_epsilon;  // resolved on the CPU: the hit epsilon where not given
    float attenuation;     // per unit of distance
    float shadow_k;        // soft shadows' penumbra factor
    float ao_distance;
    float ao_strength;
    float footprint_epsilon; // hit epsilon per unit of pixel footprint
    float shadow_epsilon;  // resolved on the CPU: the hit epsilon where not given
    uint max_steps;
    uint shadow_steps;
    uint width;            // what is dispatched
    uint height;
    uint unused;
    uint origin_x;         // where it sits in the whole image (a poster's tile)
    uint origin_y;
    uint image_width;      // the whole image, which the camera's rays span
    uint image_height;
    vec3 fog_color;        // what the fog fades toward
    float fog_density;     // per unit of distance along the camera ray
    vec3 anchor;           // the marching frame's origin in the world
    float anchor_reach;    // the largest offset below (scene::frame)
    LightParams lights[MAX_LIGHTS];     // point lights' positions in the marching frame
    MaterialParams materials[MAX_MATERIALS];
    vec4 anchors[MAX_ANCHORS]; // xyz: the offsets giving nodes their own points (scene::frame)
    BoundParams bounds[MAX_BOUNDS]; // the first BOUNDS_COUNT, in the marching frame
} P;

// NaN or infinity, tested on the bits: drivers may fold isnan() and
// isinf() away under their fast-math assumptions, but not integer logic.
bool finiteValue(float x) {
    return (floatBitsToUint(x) & 0x7f800000u) != 0x7f800000u;
}

// A distance from a user's `Glsl` node that is NaN or infinite means no
// surface here: it becomes a large distance (so it never wins a union, nor
// gives its material), and the frame counts it (TALLY_NONFINITE_DISTANCES;
// the probe, which has no tally, does not).
#ifndef PROBE
layout(std430, set = 0, binding = BINDING_TALLY) buffer Tally { uint tally[7]; };
#define NOTE_NONFINITE_DISTANCE() atomicAdd(tally[3], 1u)
#else
#define NOTE_NONFINITE_DISTANCE()
#endif
// Whether this invocation met one (for the `nan` debug view).
bool g_met_nonfinite = false;
float userDistance(float d) {
    if (finiteValue(d)) {
        return d;
    }
    g_met_nonfinite = true;
    NOTE_NONFINITE_DISTANCE();
    return 1e30;
}

// Counting distance evaluations, compiled in only when asked for, so that
// counting costs nothing otherwise. Every map function calls EVAL_COUNT().
#ifdef COUNT_EVALS
uint g_evals = 0u;
#define EVAL_COUNT() g_evals++
#else
#define EVAL_COUNT()
#endif

#endif
