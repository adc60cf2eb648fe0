#version 460
// The ambient occlusion pass: sample the scene along each primary hit's
// normal; write how open the point is (1 fully).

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
    GPixel g = readGPixel(pixel, i);
    float open = 1.0;
#if AO_SAMPLES > 0
    if (g.hit) {
        open = ambientOcclusion(g.pos, g.normal);
    }
#endif
    occlusion[i] = open;
    countEvals(i, false);
}
