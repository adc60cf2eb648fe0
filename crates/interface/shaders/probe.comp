#version 460
// Evaluates the scene at points: for each input point, mapD (the distance
// the march uses) and mapM (distance, trap and material), so tests can
// check every distance function against one computed on the CPU.

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z = 1) in;

layout(std430, set = 0, binding = PROBE_BINDING_RESULTS) writeonly buffer Results { vec4 results[]; };
layout(std430, set = 0, binding = PROBE_BINDING_POINTS) readonly buffer Points { vec4 points[]; };

// No tally here (params.glsl).
#define PROBE
#include <scene.glsl>

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= uint(points.length())) {
        return;
    }
    vec3 p = points[i].xyz;
    SceneHit h = mapM(p);
    // x: the march's distance; y: mapM's (they must agree); z: material; w: trap.
    results[i] = vec4(mapD(p), h.d, h.s.id, h.trap);
}
