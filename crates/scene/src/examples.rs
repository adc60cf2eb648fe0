//! One example of every variant of the scene format, for messages that say
//! the fix: a mistake at a node, an effect, a motion or a camera is
//! answered with the right form of the thing it was about. The test below
//! holds every variant to an example that parses where it goes.

/// The right form of a variant of the scene format, by its name.
pub fn example(variant: &str) -> Option<&'static str> {
    EXAMPLES
        .iter()
        .find(|(name, _)| *name == variant)
        .map(|(_, e)| *e)
}

/// (variant, example): nodes, effects, shadows, cameras, lights, motions,
/// textures.
pub const EXAMPLES: &[(&str, &str)] = &[
    ("Sphere", "Sphere(radius: 1)"),
    ("Box", "Box(size: (1, 0.5, 1))"),
    ("RoundBox", "RoundBox(size: (1, 0.5, 1), radius: 0.1)"),
    ("BoxFrame", "BoxFrame(size: (1, 1, 1), thickness: 0.05)"),
    ("Plane", "Plane(normal: (0, 1, 0), offset: 0)"),
    ("Torus", "Torus(major: 1, minor: 0.25)"),
    ("CappedTorus", "CappedTorus(major: 1, minor: 0.2, angle: 120)"),
    ("Cylinder", "Cylinder(radius: 0.5)"),
    ("CappedCylinder", "CappedCylinder(radius: 0.5, height: 1)"),
    ("Capsule", "Capsule(a: (0, 0, 0), b: (0, 1, 0), radius: 0.2)"),
    ("Cone", "Cone(bottom: 1, top: 0, height: 1)"),
    ("Octahedron", "Octahedron(size: 1)"),
    ("HexPrism", "HexPrism(radius: 0.5, height: 1)"),
    ("Ellipsoid", "Ellipsoid(radii: (1, 0.5, 0.7))"),
    ("Menger", "Menger(size: 1, iterations: 3)"),
    ("Mandelbulb", "Mandelbulb(power: 8, iterations: 10)"),
    ("Revolve", "Revolve(offset: 0, of: Union2D([Rect(size: (0.3, 1)), Translate2D(by: (0, 1), of: Rect(size: (0.45, 0.1)))]))"),
    ("Extrude", "Extrude(height: 0.2, of: Polygon(points: [(-1, -1), (1, -1), (0, 1)]))"),
    ("Glsl", "Glsl(file: \"shape.glsl\", lipschitz: 1)"),
    ("Ref", "Ref(\"name\")"),
    ("Union", "Union([Sphere(radius: 1), Box(size: (1, 1, 1))])"),
    ("Intersection", "Intersection([Sphere(radius: 1), Box(size: (0.8, 0.8, 0.8))])"),
    ("Subtraction", "Subtraction([Box(size: (1, 1, 1)), Sphere(radius: 1.2)])"),
    ("SmoothUnion", "SmoothUnion(radius: 0.3, of: [Sphere(radius: 1), Box(size: (1, 1, 1))])"),
    ("SmoothIntersection", "SmoothIntersection(radius: 0.2, of: [Sphere(radius: 1), Box(size: (0.8, 0.8, 0.8))])"),
    ("SmoothSubtraction", "SmoothSubtraction(radius: 0.2, of: [Box(size: (1, 1, 1)), Sphere(radius: 1.2)])"),
    ("Round", "Round(radius: 0.1, of: Box(size: (1, 1, 1)))"),
    ("Onion", "Onion(thickness: 0.05, of: Sphere(radius: 1))"),
    ("Blend", "Blend(amount: 0.5, a: Sphere(radius: 1), b: Box(size: (1, 1, 1)))"),
    ("Translate", "Translate(by: (1, 0, 0), of: Sphere(radius: 1))"),
    ("Rotate", "Rotate(axis: (0, 1, 0), degrees: 45, of: Box(size: (1, 1, 1)))"),
    ("Scale", "Scale(factor: 2, of: Sphere(radius: 1))"),
    ("Stretch", "Stretch(by: (1, 2, 1), of: Sphere(radius: 1))"),
    ("Twist", "Twist(rate: 60, of: Box(size: (0.4, 1.5, 0.4)))"),
    ("Bend", "Bend(rate: 30, of: Box(size: (1.5, 0.2, 0.2)))"),
    ("Displace", "Displace(amount: 0.05, scale: 0.5, of: Sphere(radius: 1))"),
    ("Repeat", "Repeat(period: (4, 0, 4), of: Sphere(radius: 1))"),
    ("RepeatBounded", "RepeatBounded(period: (3, 0, 0), limit: (2, 0, 0), of: Sphere(radius: 1))"),
    ("Mirror", "Mirror(axes: [X, Z], of: Translate(by: (1, 0, 1), of: Sphere(radius: 0.5)))"),
    ("Elongate", "Elongate(by: (1, 0, 0), of: Sphere(radius: 0.5))"),
    ("Polar", "Polar(count: 6, of: Translate(by: (0, 0, 2), of: Sphere(radius: 0.5)))"),
    ("CellScale", "Repeat(period: (4, 0, 4), of: CellScale(min: 0.7, max: 1.2, of: Sphere(radius: 1)))"),
    ("Pick", "Repeat(period: (4, 0, 4), of: Pick([Sphere(radius: 1), Box(size: (1, 1, 1))]))"),
    ("Material", "Material(name: \"red\", of: Sphere(radius: 1))"),
    ("Color", "Color(color: (1, 0.2, 0.1), of: Sphere(radius: 1))"),
    // Effects.
    ("Shadows", "Shadows(Soft(k: 32))"),
    ("Hard", "Shadows(Hard)"),
    ("Soft", "Soft(k: 32)"),
    ("Improved", "Improved(k: 16)"),
    ("Reflections", "Reflections(bounces: 2)"),
    ("Glow", "Glow(color: (1, 0.6, 0.8), intensity: 1, radius: 0.3)"),
    ("Attenuation", "Attenuation(coefficient: 0.05)"),
    ("Fog", "Fog(density: 0.04)"),
    ("AmbientOcclusion", "AmbientOcclusion(samples: 5, distance: 0.5, strength: 1)"),
    ("AntiAliasing", "AntiAliasing(samples: 4)"),
    ("MotionBlur", "MotionBlur(shutter: 0.02, samples: 8)"),
    ("Sky", "Sky(zenith: (0.2, 0.4, 0.8), horizon: (0.75, 0.82, 0.9))"),
    ("DepthOfField", "DepthOfField(aperture: 0.1, focus: 6, samples: 16)"),
    // Cameras.
    ("Orbit", "Orbit(target: (0, 0, 0), distance: 9, pitch: 0.5, speed: 0.5)"),
    ("LookAt", "LookAt(eye: (3, 2, 5), target: (0, 0, 0), fov: 60)"),
    ("Path", "Path(keys: [(time: 0, eye: (0, 1, 5), target: (0, 0, 0)), (time: 4, eye: (5, 2, 0), target: (0, 0, 0))])"),
    // Lights.
    ("Point", "Point(position: (5, 10, 5), color: (1, 1, 1), intensity: 1)"),
    ("Directional", "Directional(direction: (1, -1, 0), intensity: 0.8)"),
    // Motions (and a light's `Orbit`, whose name a camera shares).
    ("Static", "Static((0, 10, 0))"),
    ("Swing", "Swing(centre: (0, 10, 0), amplitude: (5, 0, 0), rate: 2)"),
    ("Keyframes", "Keyframes(keys: [(0, (0, 0, 0)), (1, (0, 1, 0))], looped: true)"),
    ("Drift", "Drift(rate: (1, 0, 0))"),
    // Textures.
    ("Checker", "Checker(other: (0, 0, 0), scale: 1)"),
    ("Stripes", "Stripes(other: (0, 0, 1), scale: 0.2, axis: Y)"),
    ("FractalLevel", "FractalLevel(colors: [(1, 0, 0), (0.6, 0, 0.6)])"),
    ("PerCell", "PerCell(colors: [(0.8, 0.7, 0.6), (0.7, 0.7, 0.7)])"),
];

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// Where an example goes, as a whole scene.
    fn in_place(name: &str, e: &str) -> String {
        let still = "camera: LookAt(eye: (0, 1, 6), target: (0, 0, 0)),";
        match name {
            "Shadows" | "Hard" | "Reflections" | "Glow" | "Attenuation" | "Fog"
            | "AmbientOcclusion" | "AntiAliasing" | "MotionBlur" | "Sky" | "DepthOfField" => {
                format!("Scene(materials: {{ \"g\": (glow: true) }}, effects: [{e}], root: Material(name: \"g\", of: Sphere(radius: 1)))")
            }
            "Soft" | "Improved" => format!("Scene(effects: [Shadows({e})], root: Sphere(radius: 1))"),
            "Orbit" | "LookAt" | "Path" => format!("Scene(camera: {e}, root: Sphere(radius: 1))"),
            "Point" | "Directional" => format!("Scene(lights: [{e}], root: Sphere(radius: 1))"),
            "Static" | "Swing" | "Keyframes" | "Drift" => {
                format!("Scene({still} lights: [Point(position: {e})], root: Sphere(radius: 1))")
            }
            "Checker" | "Stripes" | "FractalLevel" | "PerCell" => format!(
                "Scene(materials: {{ \"t\": (texture: {e}) }}, root: Repeat(period: (4, 0, 4), of: Material(name: \"t\", of: Sphere(radius: 1))))"
            ),
            "Glsl" => String::new(),
            "Ref" => format!("Scene(defs: {{ \"name\": Sphere(radius: 1) }}, root: {e})"),
            _ => format!("Scene(materials: {{ \"red\": (color: (1, 0, 0)) }}, root: {e})"),
        }
    }

    #[test]
    fn every_example_parses_where_it_goes() {
        for (name, e) in EXAMPLES {
            assert!(e.contains(name), "{name}: {e}");
            let text = in_place(name, e);
            if text.is_empty() {
                continue;
            }
            crate::Scene::from_source(&text, Path::new("example.ron"))
                .unwrap_or_else(|err| panic!("{name}: {text}: {err}"));
        }
    }

    /// Every variant of the format's enums has its example: the names are
    /// read from the types' source, so a new variant without one fails.
    #[test]
    fn every_variant_has_an_example() {
        let types = include_str!("types.rs");
        let mut seen = 0;
        for enum_name in [
            "Node", "Effect", "Shadows", "Camera", "Light", "Motion", "Texture",
        ] {
            let start = types
                .find(&format!("pub enum {enum_name}"))
                .unwrap_or_else(|| panic!("no enum {enum_name}"));
            let body = &types[start..];
            let body = &body[body.find('{').unwrap() + 1..];
            let mut depth = 0;
            let mut end = 0;
            for (i, c) in body.char_indices() {
                match c {
                    '{' | '(' => depth += 1,
                    '}' | ')' if depth == 0 => {
                        end = i;
                        break;
                    }
                    '}' | ')' => depth -= 1,
                    _ => {}
                }
            }
            let mut depth = 0;
            for line in body[..end].lines() {
                let t = line.trim();
                if depth == 0 && !t.starts_with("//") && !t.starts_with('#') {
                    let name: String = t.chars().take_while(|c| c.is_alphanumeric()).collect();
                    if name.chars().next().is_some_and(|c| c.is_ascii_uppercase()) {
                        assert!(
                            example(&name).is_some(),
                            "{enum_name}::{name} has no example"
                        );
                        seen += 1;
                    }
                }
                depth +=
                    t.matches(['{', '(']).count() as i32 - t.matches(['}', ')']).count() as i32;
            }
        }
        // Nodes 43, effects 11, shadows 3, cameras 3, lights 2, motions 5,
        // textures 4.
        assert!(seen >= 70, "only {seen} variants read");
    }
}
