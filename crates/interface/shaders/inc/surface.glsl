// What a point on a surface looks like, carried through CSG by mapM():
// hard operators pick one side's surface, smooth ones blend them.
#ifndef SURFACE_GLSL
#define SURFACE_GLSL

struct Surface {
    vec3 color;
    float emission;
    vec4 coeffs;        // ambient, diffuse, specular multipliers; shininess
    float reflectivity;
    float glow;         // 1 where the Glow effect gathers around this surface
    float id;           // material index; -1 where no material was given
};

struct SceneHit {
    float d;
    float trap; // orbit trap / carving level of fractals
    Surface s;
};

// The look of shapes without a material: white, the scene's lighting.
Surface noSurface() {
    return Surface(vec3(1.0), 0.0, vec4(1.0, 1.0, 1.0, P.shininess), 0.0, 0.0, -1.0);
}

// Blends two surfaces; t is the weight of b. A side without a material
// takes the other's, so blending never invents white.
Surface mixSurface(Surface a, Surface b, float t) {
    if (a.id < 0.0) {
        a = b;
    }
    if (b.id < 0.0) {
        b = a;
    }
    Surface s;
    s.color = mix(a.color, b.color, t);
    s.emission = mix(a.emission, b.emission, t);
    s.coeffs = mix(a.coeffs, b.coeffs, t);
    s.reflectivity = mix(a.reflectivity, b.reflectivity, t);
    s.glow = t < 0.5 ? a.glow : b.glow;
    s.id = t < 0.5 ? a.id : b.id;
    return s;
}

#endif
