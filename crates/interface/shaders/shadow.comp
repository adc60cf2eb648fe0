#version 460
// The shadow pass: from each primary hit, march toward every light that
// faces it; write each light's visibility.

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z = 1) in;

#include <scene.glsl>
#include "inc/frame.glsl"
#include "inc/shade.glsl"

void main() {
    uvec2 pixel;
    uint i;
    if (!pixelOf(pixel, i)) {
        return;
    }
    GPixel g = readGPixel(pixel, i);
    float visible[MAX_LIGHTS] = allVisible();
#if SHADOW_MODE > 0
    if (g.hit) {
        bool exhausted;
        lightVisibility(g.pos, g.normal, visible, exhausted);
        if (exhausted && countsTally()) {
            atomicAdd(tally[TALLY_EXHAUSTED_SHADOWS], 1u);
        }
    }
#endif
    visibility[i] = vec4(visible[0], visible[1], visible[2], visible[3]);
#if LIGHT_COUNT > 4
    visibility2[i] = vec4(visible[4], visible[5], visible[6], visible[7]);
#endif
    countEvals(i, false);
}
