// A sphere with ripples whose gradient reaches 1 + 0.3 * 10 = 4.
float sdf(vec3 p) {
    return length(p) - 1.0 + 0.3 * sin(10.0 * p.x);
}
