#version 460
// The compositing pass (`--aov`): for the centre sample of each pixel, the
// base colour where the ray hit, its world-space normal and its linear
// depth along the view, into buffers the host reads back and writes as
// OpenEXR. (The marching frame differs from the world by a translation
// only, so its normals are the world's.)

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z = 1) in;

#include <scene.glsl>
#include "inc/frame.glsl"

void main() {
    uvec2 pixel;
    uint i;
    if (!pixelOf(pixel, i) || PC.sample_index != 0u) {
        return;
    }
    GPixel g = readGPixel(pixel, i);
    if (g.hit) {
        albedo[i] = vec4(mapM(g.pos).s.color, 1.0);
        geometry[i] = vec4(g.normal, g.t * dot(g.dir, P.forward));
    } else {
        albedo[i] = vec4(0.0);
        geometry[i] = vec4(0.0, 0.0, 0.0, -1.0);
    }
    countEvals(i, false);
}
