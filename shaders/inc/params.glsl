// Frame parameters, one uniform block shared by every pass.
// Mirrors `render::params::Params` (std140); change both together.
#ifndef PARAMS_GLSL
#define PARAMS_GLSL

layout(std140, set = 0, binding = 1) uniform Params {
    vec4 cam_pos;     // xyz: eye; w: tan(horizontal fov / 2)
    vec4 cam_right;   // xyz: unit right vector
    vec4 cam_up;      // xyz: unit up vector
    vec4 cam_fwd;     // xyz: unit view direction
    vec4 light_pos;   // xyz: point light position
    vec4 light_color; // rgb
    vec4 glow;        // rgb: glow colour; a: intensity
    vec4 phong;       // ambient, diffuse, specular, shininess
    vec4 march;       // hit epsilon, max ray length, glow radius, attenuation coefficient
    vec4 shadow;      // penumbra k, -, -, -
    uvec4 counts;     // max steps, shadow max steps, width, height
    uvec4 flags;      // shadows on, attenuation on, glow on, -
} P;

#endif
