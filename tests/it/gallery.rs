//! Every scene shipped in `scenes/` parses, renders without a NaN or
//! infinite pixel, shows something, and keeps the distance invariant.

use crate::common;
use marcher::render::FromScene;

use marcher::render::Params;
use std::path::{Path, PathBuf};

use marcher::render::{CompiledScene, Renderer, DEFAULT_WORKGROUP};
use marcher::scene::Scene;

fn scene_files() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    v.sort();
    v
}

#[test]
fn the_gallery_has_every_scene_the_readme_shows() {
    let names: Vec<String> = scene_files()
        .iter()
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    for want in [
        "seed",
        "csg",
        "blend",
        "mirrors",
        "infinite",
        "textures",
        "fractal",
        "snowman",
        "city",
        "primitives",
        "deform",
        "bounce",
        "pendulums",
        "temple",
    ] {
        assert!(names.iter().any(|n| n == want), "no scenes/{want}.ron");
    }
}

#[test]
fn every_scene_renders_without_invalid_pixels() {
    let device = common::device();
    let (w, h) = (96, 54);
    for path in scene_files() {
        let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let mut r = Renderer::new(
            &device,
            &CompiledScene::new(&scene).unwrap(),
            [w, h],
            DEFAULT_WORKGROUP,
        )
        .unwrap();
        let f = r.frame(&Params::from_scene(&scene, 1.0)).unwrap();
        assert_eq!(
            f.invalid_pixels(),
            0,
            "{}: NaN or infinite pixels",
            path.display()
        );
        // Not a blank image: the luminance varies across it.
        let lum: Vec<f32> = (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .map(|(x, y)| common::luminance(common::rgb(&f, x, y)))
            .collect();
        let mean = lum.iter().sum::<f32>() / lum.len() as f32;
        let var = lum.iter().map(|l| (l - mean).powi(2)).sum::<f32>() / lum.len() as f32;
        assert!(
            var.sqrt() > 10.0,
            "{}: nearly uniform image (sd {})",
            path.display(),
            var.sqrt()
        );
    }
    common::assert_no_validation_errors(&device);
}

/// Guards the check above: a pixel whose colour overflows to infinity (two
/// lights of absurd but finite intensity) is caught. (NaN from a distance
/// function rarely reaches a colour: the march treats it as a miss and
/// `max` in the lighting drops it; what reaches the colour is caught the
/// same way.)
#[test]
fn an_infinite_pixel_is_caught() {
    // Scene files cannot ask for this any more (a light is at most 1e9
    // bright): the lights are set past float's range after loading, to
    // reach the GPU's count of what still could (a user's Glsl).
    let mut scene = common::scene(
        "Scene(lights: [Point(position: Static((0, 5, 5))), \
         Point(position: Static((0, 5, 5)))], root: Sphere(radius: 2))",
    );
    for l in &mut scene.file.lights {
        if let marcher::scene::types::Light::Point { intensity, .. } = l {
            *intensity = 3e38;
        }
    }
    let device = common::device();
    let mut r = Renderer::new(
        &device,
        &CompiledScene::new(&scene).unwrap(),
        [32, 18],
        DEFAULT_WORKGROUP,
    )
    .unwrap();
    let f = r.frame(&Params::from_scene(&scene, 0.0)).unwrap();
    assert!(
        f.invalid_pixels() > 0,
        "the infinite colours went unnoticed"
    );
    assert_eq!(
        f.tally.nonfinite_pixels as usize,
        f.invalid_pixels(),
        "the GPU count of non-finite pixels"
    );
    assert!(
        f.invalid_pixels() < 32 * 18,
        "the background is not invalid"
    );
}

/// The empty-ball check of `tests/it/sdf.rs`, on whole scenes around what
/// their cameras look at.
#[test]
fn no_gallery_distance_reaches_past_a_surface() {
    let device = common::device();
    for path in scene_files() {
        let scene = Scene::load(&path).unwrap();
        let view = scene.view(1.0);
        let c = (view.eye + (view.forward * 4.0).as_dvec3())
            .as_vec3()
            .to_array();
        let centres = common::points(200, c, 3.0, 3);
        let d = common::probe(&device, &scene, &centres);
        let offsets = common::points(200 * 10, [0.0; 3], 1.0, 9);
        let inner: Vec<[f32; 3]> = offsets
            .iter()
            .enumerate()
            .map(|(i, o)| {
                let (p, r) = (centres[i / 10], d[i / 10].distance.abs() * 0.995);
                let l = (o[0] * o[0] + o[1] * o[1] + o[2] * o[2]).sqrt().max(1.0);
                [
                    p[0] + o[0] * r / l,
                    p[1] + o[1] * r / l,
                    p[2] + o[2] * r / l,
                ]
            })
            .collect();
        let di = common::probe(&device, &scene, &inner);
        for (i, q) in di.iter().enumerate() {
            let outside = d[i / 10].distance > 0.0;
            if !outside && path.ends_with("fractal.ron") {
                continue; // the Mandelbulb's estimate is no distance inside it
            }
            assert!(
                (q.distance > -1e-4) == outside || q.distance.abs() < 1e-4,
                "{}: {:?} inside the empty ball of {:?} (radius {}) has distance {}",
                path.display(),
                inner[i],
                centres[i / 10],
                d[i / 10].distance,
                q.distance
            );
        }
    }
}
