// A ball whose distance is NaN in a horizontal slab (the log of a
// negative number): not defined everywhere.
float sdf(vec3 p) {
    if (abs(p.y) < 0.2) {
        return log(-1.0 - abs(p.x));
    }
    return length(p) - 1.0;
}
