//! The picture beside each primitive in docs/scenes.md is what marcher
//! renders of that row's example today: every row of the primitives table
//! names its picture, `docs/images/primitives/NAME.png`, and each picture
//! equals a render of the example in a fixed portrait scene (the goldens'
//! tolerance). `MARCHER_UPDATE_GOLDEN=1` renders them again.

use crate::common;

use std::path::{Path, PathBuf};

use common::{diff, Tolerance};

/// The portrait every primitive is shown in: its example, coloured, over
/// a floor, seen from above and to the side, with the axes it is
/// described by marked (red +X, green +Y, blue +Z, each 1.5 long).
fn portrait(example: &str) -> String {
    format!(
        "Scene(
    camera: LookAt(eye: (3.4, 2.6, 4.2), target: (0, 0, 0), fov: 55),
    lights: [Directional(direction: Static((-0.4, -1, -0.3)))],
    effects: [Shadows(Soft(k: 12))],
    lighting: (ambient: 0.35, diffuse: 0.75, specular: 0.3),
    background: (0.55, 0.62, 0.72),
    root: Union([
        Color(color: (0.95, 0.7, 0.35), of: {example}),
        Color(color: (0.9, 0.15, 0.1), of: Capsule(a: (0, -1.6, 0), b: (1.5, -1.6, 0), radius: 0.04)),
        Color(color: (0.1, 0.7, 0.2), of: Capsule(a: (0, -1.6, 0), b: (0, -0.1, 0), radius: 0.04)),
        Color(color: (0.15, 0.3, 0.95), of: Capsule(a: (0, -1.6, 0), b: (0, -1.6, 1.5), radius: 0.04)),
        Color(color: (0.8, 0.8, 0.78), of: Plane(normal: (0, 1, 0), offset: -1.6)),
    ]),
)"
    )
}

/// The primitives table's rows: (picture name, example).
fn rows() -> Vec<(String, String)> {
    let doc =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/scenes.md")).unwrap();
    let table = doc
        .split("### Primitives")
        .nth(1)
        .and_then(|t| t.split("\n### ").next())
        .expect("a Primitives section");
    let mut out = Vec::new();
    for line in table
        .lines()
        .filter(|l| l.starts_with("| ") && l.contains('`'))
    {
        let cols: Vec<&str> = line.split('|').map(str::trim).collect();
        let example = cols[2].trim_matches('`').to_string();
        if example.starts_with("Glsl") {
            continue; // needs its file
        }
        // The picture column: ![...](images/primitives/NAME.png)
        let picture = cols
            .iter()
            .find_map(|c| {
                c.split("(images/primitives/")
                    .nth(1)
                    .and_then(|r| r.split(".png)").next())
            })
            .unwrap_or_else(|| panic!("the row of `{example}` has no picture"));
        out.push((picture.to_string(), example));
    }
    out
}

fn picture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("docs/images/primitives")
        .join(format!("{name}.png"))
}

#[test]
fn every_primitive_has_its_picture_as_marcher_renders_it() {
    let device = common::device();
    let tolerance = Tolerance::for_device(&device);
    let update = std::env::var_os("MARCHER_UPDATE_GOLDEN").is_some();
    let rows = rows();
    assert!(
        rows.len() >= 16,
        "only {} primitives with pictures",
        rows.len()
    );
    let (w, h) = (120, 90);
    for (name, example) in &rows {
        let scene = common::scene(&portrait(example));
        let frame = common::render(&device, &scene, w, h, 0.0);
        if update {
            std::fs::create_dir_all(picture(name).parent().unwrap()).unwrap();
            marcher::output::write_png(&picture(name), w, h, &frame.rgba, true).unwrap();
            continue;
        }
        let golden = image::open(picture(name))
            .unwrap_or_else(|e| panic!("{}: {e} (MARCHER_UPDATE_GOLDEN=1 makes it)", name))
            .to_rgba8();
        let d = diff(&frame, &golden);
        assert!(
            tolerance.holds(&d),
            "{name}: `{example}` renders {d:?} off its picture ({tolerance:?} tolerance)"
        );
    }
    // No picture without its row.
    let dir = picture("x").parent().unwrap().to_path_buf();
    for e in std::fs::read_dir(dir).unwrap() {
        let file = e.unwrap().path();
        let stem = file.file_stem().unwrap().to_string_lossy().into_owned();
        assert!(
            rows.iter().any(|(n, _)| *n == stem),
            "{} has no row in the primitives table",
            file.display()
        );
    }
    common::assert_no_validation_errors(&device);
}
