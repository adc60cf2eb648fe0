#version 460
// One invocation per pixel: for each anti-aliasing sample, march the camera
// ray, shade the hit, follow reflections, add the glow; write the average.
// The scene (map functions and effect switches) is generated code, included
// as `scene.glsl`; the build compiles this file against the seed scene.
// The workgroup size comes from specialization constants 0 and 1.

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z = 1) in;

layout(set = 0, binding = 0, rgba8) uniform writeonly image2D out_image;
#ifdef COUNT_EVALS
// Distance evaluations per pixel, when the host asks for them.
layout(std430, set = 0, binding = 2) writeonly buffer Counts { uint counts[]; };
#endif

#include <scene.glsl>
#include "inc/shade.glsl"

vec3 trace(vec3 ro, vec3 rd) {
    vec3 color = vec3(0.0);
    vec3 weight = vec3(1.0);
    for (int bounce = 0; bounce <= REFLECTION_BOUNCES; bounce++) {
        March m = march(ro, rd);
        vec3 c = P.background.rgb;
        Surface s = noSurface();
        vec3 p = ro + rd * m.t;
        vec3 n = vec3(0.0);
        if (m.hit) {
            s = mapM(p).s;
            n = estimateNormal(p, P.march.z);
            c = shade(p, n, rd, m.t, s);
        }
#if GLOW
        // The halo shows around glowing surfaces, not on them: a ray that
        // ends on one keeps its shaded colour (the seed's look).
        if (!(m.hit && s.glow > 0.5)) {
            c += P.glow.rgb * P.glow.a * m.glow;
        }
#endif
        color += weight * c;
#if REFLECTION_BOUNCES > 0
        if (!m.hit || s.reflectivity <= 0.0) {
            break;
        }
        // The surface's own colour gives way to what it reflects.
        color -= weight * c * s.reflectivity;
        weight *= s.reflectivity;
        ro = p + n * (4.0 * P.march.x);
        rd = reflect(rd, n);
#else
        break;
#endif
    }
    return color;
}

// NaN or infinity, tested on the bits: drivers may fold isnan() and
// isinf() away under their fast-math assumptions, but not integer logic.
bool finite(vec3 c) {
    uvec3 exponent = floatBitsToUint(c) & 0x7f800000u;
    return all(notEqual(exponent, uvec3(0x7f800000u)));
}

void main() {
    uvec2 pixel = gl_GlobalInvocationID.xy;
    uvec2 extent = P.counts.zw;
    if (pixel.x >= extent.x || pixel.y >= extent.y) {
        return;
    }
    vec3 color = vec3(0.0);
    // A sample that came out NaN or infinite marks the pixel with alpha 0,
    // so that tests (and a user looking at the PNG) can see it.
    bool invalid = false;
    for (int i = 0; i < AA_SAMPLES; i++) {
        // Sample 0 at the pixel centre, the rest on the R2 sequence
        // (Roberts 2018), which covers the pixel evenly for any count.
        vec2 jitter = i == 0 ? vec2(0.5) : fract(vec2(0.5) + float(i) * vec2(0.7548776662, 0.5698402910));
        // [-1, 1] across the width, y up, square pixels.
        vec2 uv = (2.0 * (vec2(pixel) + jitter) - vec2(extent)) / float(extent.x);
        uv.y = -uv.y;
        vec3 rd = normalize(P.cam_fwd.xyz + P.cam_pos.w * (uv.x * P.cam_right.xyz + uv.y * P.cam_up.xyz));
        vec3 c = trace(P.cam_pos.xyz, rd);
        invalid = invalid || !finite(c);
        color += clamp(c, 0.0, 1.0);
    }
    imageStore(out_image, ivec2(pixel), vec4(color / float(AA_SAMPLES), invalid ? 0.0 : 1.0));
#ifdef COUNT_EVALS
    counts[pixel.y * extent.x + pixel.x] = g_evals;
#endif
}
