#version 460
// One invocation per pixel: march the camera ray, shade the hit, add the
// glow, write the storage image. The workgroup size comes from
// specialization constants 0 and 1 so the host can choose it.

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z = 1) in;

layout(set = 0, binding = 0, rgba8) uniform writeonly image2D out_image;

#include "inc/params.glsl"
#include "inc/seed_scene.glsl"
#include "inc/shade.glsl"

void main() {
    uvec2 pixel = gl_GlobalInvocationID.xy;
    uvec2 extent = P.counts.zw;
    if (pixel.x >= extent.x || pixel.y >= extent.y) {
        return;
    }
    // Pixel centre in [-1, 1] across the width, y up, square pixels.
    vec2 uv = (2.0 * (vec2(pixel) + 0.5) - vec2(extent)) / float(extent.x);
    uv.y = -uv.y;
    float tan_half = P.cam_pos.w;
    vec3 rd = normalize(P.cam_fwd.xyz + tan_half * (uv.x * P.cam_right.xyz + uv.y * P.cam_up.xyz));
    vec3 ro = P.cam_pos.xyz;

    March m = march(ro, rd);
    vec3 color = vec3(0.0);
    if (m.hit) {
        color = shade(ro + rd * m.t, rd, m.t, m.mat);
    }
    // The halo shows around the sponges, not on them: a ray that ends on a
    // glowing surface keeps its shaded colour (the seed's look, Figure 4).
    if (!(m.hit && glows(m.mat))) {
        color += P.glow.rgb * P.glow.a * m.glow;
    }
    imageStore(out_image, ivec2(pixel), vec4(clamp(color, 0.0, 1.0), 1.0));
}
