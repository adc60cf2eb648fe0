// Frame parameters, one uniform block shared by every pass. Everything here
// changes without a recompile; what changes code is a #define from the
// scene's generated code. Mirrors `render::params::Params` (std140).
#ifndef PARAMS_GLSL
#define PARAMS_GLSL

#define MAX_LIGHTS 8
#define MAX_MATERIALS 16
#define MAX_LEVEL_COLORS 6

struct LightParams {
    vec4 pos;   // xyz: position, or direction of travel; w: 0 point, 1 directional
    vec4 color; // rgb: colour times intensity
};

struct MaterialParams {
    vec4 color;  // rgb: colour; a: emission
    vec4 other;  // rgb: a texture's second colour; a: reflectivity
    vec4 coeffs; // ambient, diffuse, specular multipliers; shininess (0: the scene's)
    vec4 extra;  // texture scale, glows (0/1), fractal level colour count, -
    vec4 levels[MAX_LEVEL_COLORS];
};

layout(std140, set = 0, binding = 1) uniform Params {
    vec4 cam_pos;     // xyz: eye; w: tan(horizontal fov / 2)
    vec4 cam_right;   // xyz: unit right vector
    vec4 cam_up;      // xyz: unit up vector
    vec4 cam_fwd;     // xyz: unit view direction
    vec4 phong;       // ambient, diffuse, specular, shininess
    vec4 march;       // hit epsilon, max ray length, normal epsilon, time
    vec4 glow;        // rgb: glow colour; a: intensity
    vec4 effects;     // glow radius, attenuation coefficient, shadow k, AO distance
    vec4 effects2;    // AO strength, hit epsilon per unit of pixel footprint, shadow epsilon (0: the hit epsilon), -
    vec4 background;  // rgb
    uvec4 counts;     // max steps, shadow max steps, width, height
    LightParams lights[MAX_LIGHTS];
    MaterialParams materials[MAX_MATERIALS];
} P;

// Counting distance evaluations, compiled in only when asked for, so that
// counting costs nothing otherwise. Every map function calls EVAL_COUNT().
#ifdef COUNT_EVALS
uint g_evals = 0u;
#define EVAL_COUNT() g_evals++
#else
#define EVAL_COUNT()
#endif

#endif
