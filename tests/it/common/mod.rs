//! Shared helpers for the integration tests, which run on whatever Vulkan
//! device the loader offers (lavapipe in CI).

use marcher::render::FromScene;
use std::sync::Arc;

use marcher::render::params::Params;
use marcher::render::{CompiledScene, Frame, Renderer, DEFAULT_WORKGROUP};
use marcher::scene::Scene;
use marcher::vulkan::Device;

/// Sends the library's log (the validation layer's messages among it) to
/// the test's captured output, shown when a test fails. `RUST_LOG`
/// overrides the level.
pub fn logger() {
    let _ = env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn"))
        .is_test(true)
        .try_init();
}

/// Opens the default device and checks that validation is really on, so
/// that "zero validation errors" means something: with
/// `MARCHER_VALIDATION=0` (or without the layer) these tests fail rather
/// than pass vacuously.
pub fn device() -> Arc<Device> {
    logger();
    let device = Device::open(None).expect("a Vulkan device (run scripts/setup.sh)");
    require_validation(&device);
    device
}

/// Fails unless the validation layer is on for this device's instance.
pub fn require_validation(device: &Device) {
    assert!(
        device.instance.validation(),
        "this test checks for validation errors, so it needs VK_LAYER_KHRONOS_validation \
         (Debian package vulkan-validationlayers) and MARCHER_VALIDATION unset or 1"
    );
}

/// Whether the device is lavapipe (Mesa's CPU driver), whose renders are
/// bit-identical from run to run, so image tests can hold it to (nearly)
/// exact.
pub fn is_lavapipe(device: &Device) -> bool {
    device.adapter.name.contains("llvmpipe")
}

/// Renders one frame of `scene` at time `t` and checks no validation error
/// was reported while doing so.
pub fn render(device: &Arc<Device>, scene: &Scene, width: u32, height: u32, t: f32) -> Frame {
    render_with(device, scene, width, height, t, |_| {})
}

/// The mean FLIP of `test` against `reference`, through the FLIP library
/// here (not marcher's own use of it), at its default pixels per degree.
pub fn flip(test: &Frame, reference: &Frame) -> f64 {
    let rgb =
        |f: &Frame| -> Vec<u8> { f.rgba.chunks(4).flat_map(|c| [c[0], c[1], c[2]]).collect() };
    let map = nv_flip::flip(
        nv_flip::FlipImageRgb8::with_data(reference.width, reference.height, &rgb(reference)),
        nv_flip::FlipImageRgb8::with_data(test.width, test.height, &rgb(test)),
        nv_flip::DEFAULT_PIXELS_PER_DEGREE,
    );
    f64::from(nv_flip::FlipPool::from_image(&map).mean())
}

/// A frame at t = 1 from an instrumented renderer: its per-pixel
/// evaluation counts and depth.
pub fn instrumented(device: &Arc<Device>, scene: &Scene, width: u32, height: u32) -> Frame {
    let mut r = Renderer::new(
        device,
        &CompiledScene::with(scene, true).unwrap(),
        [width, height],
        DEFAULT_WORKGROUP,
    )
    .unwrap();
    r.frame_at(&Params::shutter(scene, 1.0, None)).unwrap()
}

/// `render`, with the frame's uniforms changed by `change` first.
pub fn render_with(
    device: &Arc<Device>,
    scene: &Scene,
    width: u32,
    height: u32,
    t: f32,
    change: impl FnMut(&mut Params),
) -> Frame {
    let mut renderer = Renderer::new(
        device,
        &CompiledScene::new(scene).unwrap(),
        [width, height],
        DEFAULT_WORKGROUP,
    )
    .unwrap();
    // A block for each of motion blur's times (one without it).
    let mut params = Params::shutter(scene, t, None);
    params.iter_mut().for_each(change);
    let frame = renderer.frame_at(&params).unwrap();
    drop(renderer);
    assert_no_validation_errors(device);
    frame
}

/// Waits (at most a minute) until a file a child process writes appears.
pub fn wait_for(path: &std::path::Path) {
    let start = std::time::Instant::now();
    while !path.exists() {
        assert!(
            start.elapsed().as_secs() < 60,
            "{} did not appear",
            path.display()
        );
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
}

/// Sends a signal (`-INT`, `-KILL`) to a process with kill(1).
pub fn signal(pid: u32, sig: &str) {
    let ok = std::process::Command::new("kill")
        .args([sig, &pid.to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill {sig} {pid}");
}

pub fn assert_no_validation_errors(device: &Device) {
    require_validation(device);
    assert_eq!(
        device.instance.validation_errors(),
        0,
        "validation errors were reported (the layer's messages are in the captured output)"
    );
}

/// RGB of pixel (x, y) as floats in 0..255.
pub fn rgb(frame: &Frame, x: u32, y: u32) -> [f32; 3] {
    let i = ((y * frame.width + x) * 4) as usize;
    let p = &frame.rgba[i..i + 3];
    [f32::from(p[0]), f32::from(p[1]), f32::from(p[2])]
}

/// Mean RGB over a (2r+1)^2 window centred on (x, y), clipped to the image.
pub fn mean_rgb(frame: &Frame, x: f32, y: f32, r: i32) -> [f32; 3] {
    let mut sum = [0.0; 3];
    let mut n = 0.0;
    for dy in -r..=r {
        for dx in -r..=r {
            let px = x as i32 + dx;
            let py = y as i32 + dy;
            if px < 0 || py < 0 || px >= frame.width as i32 || py >= frame.height as i32 {
                continue;
            }
            let c = rgb(frame, px as u32, py as u32);
            for k in 0..3 {
                sum[k] += c[k];
            }
            n += 1.0;
        }
    }
    sum.map(|s| s / n)
}

pub fn luminance([r, g, b]: [f32; 3]) -> f32 {
    0.2126 * r + 0.7152 * g + 0.0722 * b
}

pub mod reference;

use marcher::render::probe::Sample;
use marcher::render::Probe;

/// A scene from RON text, panicking with the error on a mistake.
pub fn scene(text: &str) -> Scene {
    Scene::from_source(text, std::path::Path::new("test.ron")).unwrap_or_else(|e| panic!("{e}"))
}

/// Evaluates a scene's distance functions at points on the GPU.
pub fn probe(device: &Arc<Device>, scene: &Scene, points: &[[f32; 3]]) -> Vec<Sample> {
    let mut probe = Probe::new(device, scene).unwrap();
    let out = probe.eval(points).unwrap();
    drop(probe);
    assert_no_validation_errors(device);
    out
}

/// Deterministic pseudo-random points in a cube of half side `r` about `c`.
pub fn points(n: usize, c: [f32; 3], r: f32, seed: u64) -> Vec<[f32; 3]> {
    let mut s = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let mut next = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
    };
    (0..n)
        .map(|_| [c[0] + r * next(), c[1] + r * next(), c[2] + r * next()])
        .collect()
}

/// How many pixels of two RGBA images differ in some channel by more than
/// `levels` (0: any difference at all).
pub fn pixels_differing(a: &[u8], b: &[u8], levels: u8) -> usize {
    a.chunks(4)
        .zip(b.chunks(4))
        .filter(|(x, y)| x.iter().zip(y.iter()).any(|(p, q)| p.abs_diff(*q) > levels))
        .count()
}

/// The per-pixel error between two images of RGB pixels (the mean over
/// the channels of the difference in levels): its mean and its 99th
/// percentile over the pixels.
pub fn mean_and_p99(
    a: impl Iterator<Item = [u8; 3]>,
    b: impl Iterator<Item = [u8; 3]>,
) -> (f32, f32) {
    let mut d: Vec<f32> = a
        .zip(b)
        .map(|(p, q)| {
            (0..3)
                .map(|k| (f32::from(p[k]) - f32::from(q[k])).abs())
                .sum::<f32>()
                / 3.0
        })
        .collect();
    let mean = d.iter().sum::<f32>() / d.len() as f32;
    d.sort_by(f32::total_cmp);
    (mean, d[d.len() * 99 / 100])
}

/// Every scene file under `scenes/`, subfolders included, sorted.
pub fn scene_files() -> Vec<std::path::PathBuf> {
    fn walk(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|e| e == "ron") {
                out.push(p);
            }
        }
    }
    let mut v = Vec::new();
    walk(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes"),
        &mut v,
    );
    v.sort();
    v
}

// ------------------------------------------------- the binary, end to end

/// Runs the `marcher` binary with `args` (log level warn).
pub fn marcher(args: &[&str]) -> std::process::Output {
    marcher_env(args, &[])
}

/// As `marcher`, with extra environment variables.
pub fn marcher_env(args: &[&str], env: &[(&str, &str)]) -> std::process::Output {
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_marcher"));
    cmd.args(args).env("RUST_LOG", "warn");
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.output().unwrap()
}

pub fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

pub fn stdout(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The names in a folder, sorted.
pub fn files_in(dir: &std::path::Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

// ------------------------------------------------------- golden images

/// The difference between a render and a golden.
#[derive(Debug)]
pub struct Diff {
    pub mean: f32,
    pub p99: f32,
    /// Share of pixels more than 2 levels off in some channel.
    pub over2: f32,
}

pub fn diff(frame: &Frame, golden: &image::RgbaImage) -> Diff {
    assert_eq!((frame.width, frame.height), golden.dimensions());
    let rgb = |p: &[u8]| [p[0], p[1], p[2]];
    let (mean, p99) = mean_and_p99(
        frame.rgba.chunks(4).map(rgb),
        golden.as_raw().chunks(4).map(rgb),
    );
    // Alpha too: it marks NaN pixels.
    let over = pixels_differing(&frame.rgba, golden.as_raw(), 2);
    Diff {
        mean,
        p99,
        over2: over as f32 / (frame.width * frame.height) as f32,
    }
}

/// How close a render must be to its golden: nearly exact on lavapipe,
/// which renders bit for bit the same; a portable tolerance elsewhere.
#[derive(Clone, Copy, Debug)]
pub enum Tolerance {
    Lavapipe,
    Portable,
}

impl Tolerance {
    pub fn for_device(device: &marcher::vulkan::Device) -> Self {
        if is_lavapipe(device) {
            Tolerance::Lavapipe
        } else {
            Tolerance::Portable
        }
    }

    pub fn holds(self, d: &Diff) -> bool {
        match self {
            Tolerance::Lavapipe => d.mean <= 0.05 && d.over2 <= 0.002,
            Tolerance::Portable => d.mean <= 1.0 && d.p99 <= 12.0,
        }
    }
}
