#version 460
// The reflection pass: from each reflective primary hit, follow the mirror
// direction for up to REFLECTION_BOUNCES bounces, shading each hit fully
// (its own shadows and occlusion), and write the colour seen and how much
// of it shows.

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z = 1) in;

#include <scene.glsl>
#include "inc/frame.glsl"
#include "inc/shade.glsl"

// The colour along a ray, glow included, with the surface it ends on.
vec3 traceOnce(vec3 ro, vec3 rd, out bool hit, out vec3 p, out vec3 n, out Surface s) {
    March m = march(ro, rd);
    hit = m.hit;
    p = ro + rd * m.t;
    n = vec3(0.0);
    s = noSurface();
    vec3 c = skyColour(rd);
    if (m.hit) {
        s = mapM(p).s;
        bool stable;
        n = estimateNormal(p, P.normal_epsilon, rd, m.t, stable);
        float visible[MAX_LIGHTS] = allVisible();
#if SHADOW_MODE > 0
        bool exhausted;
        lightVisibility(p, n, visible, exhausted);
#endif
        float open = 1.0;
#if AO_SAMPLES > 0
        open = ambientOcclusion(p, n);
#endif
        c = shade(p, n, rd, m.t, s, visible, open);
    }
#if GLOW
    if (!(m.hit && s.glow > 0.5)) {
        c += P.glow_color * P.glow_intensity * m.glow;
    }
#endif
    return c;
}

void main() {
    uvec2 pixel;
    uint i;
    if (!pixelOf(pixel, i)) {
        return;
    }
    GPixel g = readGPixel(pixel, i);
    vec4 result = vec4(0.0);
#if REFLECTION_BOUNCES > 0
    if (g.hit) {
        Surface s = mapM(g.pos).s;
        if (s.reflectivity > 0.0) {
            vec3 p = g.pos;
            vec3 n = g.normal;
            vec3 rd = g.dir;
            // Each bounce's colour gives way to what it reflects in turn.
            vec3 color = vec3(0.0);
            float weight = 1.0;
            for (int b = 0; b < REFLECTION_BOUNCES; b++) {
                rd = reflect(rd, n);
                bool hit;
                Surface next;
                vec3 c = traceOnce(offsetFrom(p, n), rd, hit, p, n, next);
                float keep = (hit && b + 1 < REFLECTION_BOUNCES) ? next.reflectivity : 0.0;
                color += weight * (1.0 - keep) * c;
                weight *= keep;
                if (keep <= 0.0) {
                    break;
                }
            }
            result = vec4(color, s.reflectivity);
        }
    }
#endif
    reflected[i] = result;
    countEvals(i, false);
}
