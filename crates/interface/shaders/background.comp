#version 460
// The background pass (the fast method): the tiles no camera ray of which
// comes near any of the scene's regions (crates/gpu/src/render/tiles.rs), which the
// other passes are not dispatched to. Each pixel gets what the primary and
// composite passes would have given it, a miss that gathered no glow: a
// miss in the G-buffer (for the passes that read it whole: --aov's), no
// evaluations, and the background in the image.

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z = 1) in;

#include <scene.glsl>
#include "inc/frame.glsl"

void main() {
    uvec2 pixel;
    uint i;
    if (!pixelOf(pixel, i)) {
        return;
    }
    writeGPixel(i, false, 0.0, vec3(0.0), 0.0);
#ifdef WRITE_DEPTH
    if (PC.sample_index == 0u) {
        depth[i] = -1.0;
    }
#endif
    vec3 c = missColour(cameraRay(pixel, PC.sample_index));
    writeSample(pixel, i, c, finite(c) ? 0.0 : 1.0);
    countEvals(i, PC.sample_index == 0u);
}
