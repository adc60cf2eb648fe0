#version 460
// The composite pass: light each primary hit, marching its shadow rays
// toward every light that faces it where the scene has shadows, with the
// other passes' results (occlusion, reflections), add the glow and the
// background, accumulate the sample, and write the image after the last.
// (The shadow rays were once a pass of their own, writing each light's
// visibility for this one to read: on lavapipe the seed's frame took a
// third longer so, for the same rays.)

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z = 1) in;

#include <scene.glsl>
#include "inc/frame.glsl"
#include "inc/shade.glsl"

#if DEBUG_VIEW > 0
// A grey that keeps the picture's shapes under a debug view's colours.
vec3 greyOf(vec3 c, bool nonfinite) {
    return vec3(nonfinite ? 0.0 : 0.25 * clamp(dot(c, vec3(0.2126, 0.7152, 0.0722)), 0.0, 1.0));
}

// Black, blue, green, yellow, white as x goes from 0 to 1.
vec3 heat(float x) {
    const vec3 stops[5] = vec3[5](vec3(0.0), vec3(0.0, 0.2, 1.0), vec3(0.0, 0.9, 0.2),
                                  vec3(1.0, 0.9, 0.0), vec3(1.0));
    float f = clamp(x, 0.0, 1.0) * 4.0;
    int k = min(int(f), 3);
    return mix(stops[k], stops[k + 1], f - float(k));
}

// What the debug view shows for this pixel (g.glow holds what the primary
// pass wrote for it).
vec3 debugColour(GPixel g, vec3 shaded, bool nonfinite) {
#if DEBUG_VIEW == DEBUG_STEPS
    return heat(g.glow / float(max(P.max_steps, 1u)));
#elif DEBUG_VIEW == DEBUG_EXHAUSTED
    return g.glow > 1.5 ? vec3(1.0, 0.9, 0.0) : g.glow > 0.5 ? vec3(1.0, 0.0, 0.0)
                                                            : greyOf(shaded, nonfinite);
#elif DEBUG_VIEW == DEBUG_NORMALS
    return g.hit ? 0.5 * g.normal + 0.5 : vec3(0.0);
#else
    return nonfinite ? vec3(1.0, 0.0, 1.0) : g.glow > 0.5 ? vec3(0.0, 1.0, 1.0)
                                                          : greyOf(shaded, nonfinite);
#endif
}
#endif

void main() {
    uvec2 pixel;
    uint i;
    if (!pixelOf(pixel, i)) {
        return;
    }
    GPixel g = readGPixel(pixel, i);
    bool hit = g.hit;
    vec3 c = missColour(g.dir);
    Surface s = noSurface();
    if (hit) {
        s = mapM(g.pos).s;
        float visible[MAX_LIGHTS];
#if SHADOW_MODE > 0
        bool exhausted;
        lightVisibility(g.pos, g.normal, visible, exhausted);
        if (exhausted && countsTally()) {
            atomicAdd(tally[TALLY_EXHAUSTED_SHADOWS], 1u);
        }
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
#if FOG
        c = mix(P.fog_color, c, exp(-P.fog_density * g.t));
#endif
    }
#if GLOW && DEBUG_VIEW == 0
    // The halo shows around glowing surfaces, not on them: a ray that ends
    // on one keeps its shaded colour (the seed's look).
    if (!(hit && s.glow > 0.5)) {
        c += P.glow_color * P.glow_intensity * g.glow;
    }
#endif
    // A sample that came out NaN or infinite marks the pixel with alpha 0,
    // so that tests (and a user looking at the PNG) can see it.
    float invalid = finite(c) ? 0.0 : 1.0;
#if DEBUG_VIEW > 0
    c = debugColour(g, c, invalid > 0.5);
#endif
    writeSample(pixel, i, c, invalid);
    countEvals(i, false);
}
