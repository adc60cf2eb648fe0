#version 460
// The composite pass: light each primary hit with the other passes'
// results (shadows, occlusion, reflections), add the glow and the
// background, accumulate the sample, and write the image after the last.

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z = 1) in;

#include <scene.glsl>
#include "inc/frame.glsl"
#include "inc/shade.glsl"

// Every component finite (finiteValue, params.glsl, tests the bits).
bool finite(vec3 c) {
    return finiteValue(c.x) && finiteValue(c.y) && finiteValue(c.z);
}

void main() {
    uvec2 pixel;
    uint i;
    if (!pixelOf(pixel, i)) {
        return;
    }
    GPixel g = readGPixel(pixel, i);
    bool hit = g.hit;
    vec3 c = P.background;
    Surface s = noSurface();
    if (hit) {
        s = mapM(g.pos).s;
        float visible[MAX_LIGHTS];
#if SHADOW_MODE > 0
        vec4 v0 = visibility[i];
#if LIGHT_COUNT > 4
        vec4 v1 = visibility2[i];
#else
        vec4 v1 = vec4(1.0);
#endif
        visible = float[MAX_LIGHTS](v0.x, v0.y, v0.z, v0.w, v1.x, v1.y, v1.z, v1.w);
#else
        visible = allVisible();
#endif
#if AO_SAMPLES > 0
        float open = occlusion[i];
#else
        float open = 1.0;
#endif
        c = shade(g.pos, g.normal, g.dir, g.t, s, visible, open);
#if REFLECTION_BOUNCES > 0
        vec4 r = reflected[i];
        c = mix(c, r.rgb, r.a);
#endif
    }
#if GLOW
    // The halo shows around glowing surfaces, not on them: a ray that ends
    // on one keeps its shaded colour (the seed's look).
    if (!(hit && s.glow > 0.5)) {
        c += P.glow_color * P.glow_intensity * g.glow;
    }
#endif
    // A sample that came out NaN or infinite marks the pixel with alpha 0,
    // so that tests (and a user looking at the PNG) can see it.
    float invalid = finite(c) ? 0.0 : 1.0;
    vec4 sum = vec4(clamp(c, 0.0, 1.0), invalid);
    if (PC.sample_index > 0u) {
        vec4 before = accum[i];
        sum = vec4(before.rgb + sum.rgb, max(before.a, invalid));
    }
    accum[i] = sum;
    if (PC.sample_index + 1u == uint(AA_SAMPLES)) {
        imageStore(out_image, ivec2(pixel), vec4(sum.rgb / float(AA_SAMPLES), sum.a > 0.5 ? 0.0 : 1.0));
        if (sum.a > 0.5) {
            atomicAdd(tally[TALLY_NONFINITE], 1u);
        }
    }
    countEvals(i, false);
}
