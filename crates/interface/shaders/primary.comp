#version 460
// The primary pass: march each sample's camera ray, estimate the normal at
// the hit, gather the glow along the way; write the G-buffer.

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z = 1) in;

#include <scene.glsl>
#include "inc/frame.glsl"
#include "inc/march.glsl"

void main() {
    uvec2 pixel;
    uint i;
    if (!pixelOf(pixel, i)) {
        return;
    }
    vec3 ro = cameraOrigin(PC.sample_index);
    vec3 rd = cameraRay(pixel, PC.sample_index);
    March m = march(ro, rd);
    vec3 p = ro + rd * m.t;
    bool stable = true;
    vec3 n = m.hit ? estimateNormal(p, P.normal_epsilon, rd, m.t, stable) : vec3(0.0);
#if DEBUG_VIEW == DEBUG_STEPS
    m.glow = float(m.steps);
#elif DEBUG_VIEW == DEBUG_EXHAUSTED
    m.glow = m.exhausted ? (m.hit ? 2.0 : 1.0) : 0.0;
#elif DEBUG_VIEW == DEBUG_NAN
    m.glow = g_met_nonfinite ? 1.0 : 0.0;
#endif
    writeGPixel(i, m.hit, m.t, n, m.glow);
    if (m.exhausted && countsTally()) {
        atomicAdd(tally[m.hit ? TALLY_EXHAUSTED_HITS : TALLY_EXHAUSTED_MISSES], 1u);
    }
    if (m.hit && m.t == 0.0 && countsTally()) {
        atomicAdd(tally[TALLY_HITS_AT_START], 1u);
    }
    if (!stable && countsTally()) {
        atomicAdd(tally[TALLY_UNSTABLE_NORMALS], 1u);
    }
#ifdef WRITE_DEPTH
    if (PC.sample_index == 0u) {
        depth[i] = m.hit ? m.t : -1.0;
    }
#endif
    countEvals(i, PC.sample_index == 0u);
}
