//! The viewer in a real window, under Xvfb, on lavapipe: it opens, renders,
//! survives resizes (one to a tiny size), takes a screenshot that matches a
//! headless render, reloads an edited scene (and keeps the last good one
//! through a broken edit), and runs thousands of frames in flat memory.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// An Xvfb server of our own, on a display number it picks itself (so no
/// two tests, and no stale lock of an earlier run, can collide).
struct Xvfb {
    child: Child,
    display: String,
    /// Kept open while the server runs: were it closed, a later write of
    /// the server's to it would end the server with SIGPIPE.
    _stdout: std::io::BufReader<std::process::ChildStdout>,
}

impl Xvfb {
    fn start() -> Self {
        Self::with_screen("1024x768x24")
    }

    fn with_screen(screen: &str) -> Self {
        use std::io::BufRead;
        let _one_at_a_time = XVFB_STARTS_AND_STOPS
            .lock()
            .unwrap_or_else(|e| e.into_inner());
        let mut child = Command::new("Xvfb")
            .args([
                "-displayfd",
                "1",
                "-screen",
                "0",
                screen,
                "-nolisten",
                "tcp",
                // No reset when the last client leaves: the xdotool calls
                // that look for the window each connect and go, and a
                // viewer connecting while the server reset after one found
                // no display (once in a full run, on two loaded cores).
                "-noreset",
            ])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("Xvfb (Debian package xvfb; scripts/setup.sh installs it)");
        // Xvfb writes its display number once it accepts connections.
        let mut line = String::new();
        let mut stdout = std::io::BufReader::new(child.stdout.take().unwrap());
        stdout.read_line(&mut line).unwrap();
        let n: u32 = line.trim().parse().unwrap_or_else(|_| {
            let _ = child.kill();
            panic!("Xvfb did not start: {line:?}")
        });
        Self {
            child,
            display: format!(":{n}"),
            _stdout: stdout,
        }
    }

    fn view(&self, args: &[&str], env: &[(&str, &str)]) -> Child {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_marcher"));
        // Out of the repository: what a stray key or click saves (the
        // built-in seed's tuned copy, a screenshot) goes to the temporary
        // folder. (Every path these tests pass is absolute.)
        cmd.current_dir(std::env::temp_dir())
            .arg("view")
            .args(args)
            .env("DISPLAY", &self.display)
            .env_remove("WAYLAND_DISPLAY")
            .env("RUST_LOG", "warn")
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        for (k, v) in env {
            cmd.env(k, v);
        }
        cmd.spawn().unwrap()
    }
}

impl Xvfb {
    /// The viewer on a copy of the seed scene in `dir`, run from there: what
    /// it saves (Ctrl+S, F12) goes beside the copy. Returns the copy's path.
    fn view_seed_copy(&self, dir: &Path, args: &[&str]) -> (Child, PathBuf) {
        let scene = dir.join("seed.ron");
        std::fs::copy(
            concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/seed.ron"),
            &scene,
        )
        .unwrap();
        let child = Command::new(env!("CARGO_BIN_EXE_marcher"))
            .current_dir(dir)
            .arg("view")
            .arg(&scene)
            .args(args)
            .env("DISPLAY", &self.display)
            .env_remove("WAYLAND_DISPLAY")
            .env("MARCHER_VALIDATION", "0")
            .env("RUST_LOG", "warn")
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        (child, scene)
    }
}

/// Held while a server starts and while one stops. A server stopping
/// removes its lock file before its socket: one starting meanwhile could
/// take the freed display number and lose its fresh socket to the other's
/// cleanup, and its viewer then finds no display (seen three times in a
/// day of runs, tests starting as others ended).
static XVFB_STARTS_AND_STOPS: std::sync::Mutex<()> = std::sync::Mutex::new(());

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _one_at_a_time = XVFB_STARTS_AND_STOPS
            .lock()
            .unwrap_or_else(|e| e.into_inner());
        // SIGTERM, so that Xvfb removes its lock and socket (a kill would
        // leave them for a later run to trip over).
        let _ = Command::new("kill")
            .arg(self.child.id().to_string())
            .status();
        let _ = self.child.wait();
    }
}

fn finish(child: Child) -> Output {
    child.wait_with_output().unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// The per-pixel error between two RGB images (see common::mean_and_p99).
fn mean_and_p99(a: &image::RgbImage, b: &image::RgbImage) -> (f32, f32) {
    common::mean_and_p99(a.pixels().map(|p| p.0), b.pixels().map(|p| p.0))
}

/// Both ways to the window: the compute pass writing the swapchain image
/// (lavapipe's X11 swapchain allows storage), and the blit.
#[test]
fn the_viewer_renders_resizes_and_matches_a_headless_render() {
    let x = Xvfb::start();
    let dir = tempfile::tempdir().unwrap();
    let headless = dir.path().join("headless.png");
    let o = Command::new(env!("CARGO_BIN_EXE_marcher"))
        .args([
            "render",
            "--width",
            "320",
            "--height",
            "180",
            "--time",
            "1",
            "-o",
            headless.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    let rendered = image::open(&headless).unwrap().to_rgb8();
    for path in ["direct", "blit"] {
        let shot = dir.path().join(format!("{path}.png"));
        let o = finish(x.view(
            &[
                "--present",
                path,
                "--report",
                "--windowed",
                "320x180",
                "--frames",
                "90",
                "--time",
                "1",
                "--paused",
                "--no-panel",
                "--resize-at",
                "20:200x120",
                "--resize-at",
                "40:1x1",
                "--resize-at",
                "60:320x180",
                "--screenshot",
                shot.to_str().unwrap(),
            ],
            &[("MARCHER_VALIDATION", "1")],
        ));
        let err = text(&o.stderr);
        assert!(o.status.success(), "{path}: {err}");
        assert!(
            !err.to_lowercase().contains("vulkan"),
            "{path}: validation messages: {err}"
        );
        let out = text(&o.stdout);
        assert!(
            out.contains(&format!("presented by {path}:")),
            "{path}: {out}"
        );
        let viewed = image::open(&shot).unwrap().to_rgb8();
        assert_eq!(viewed.dimensions(), (320, 180));
        // The same passes at the same size and time, written or blitted
        // 1:1: identical on lavapipe; the tolerance leaves room for a
        // driver's blit.
        let (mean, p99) = mean_and_p99(&viewed, &rendered);
        assert!(
            mean <= 0.5 && p99 <= 4.0,
            "{path}: viewer against headless: mean {mean}, p99 {p99}"
        );
        // And it is the seed scene, not a blank window.
        assert!(viewed.pixels().filter(|p| p[0] > 150 && p[1] < 60).count() > 500);
    }
}

#[test]
fn direct_presentation_cannot_scale() {
    let o = Command::new(env!("CARGO_BIN_EXE_marcher"))
        .args(["view", "--present", "direct", "--scale", "0.5"])
        .output()
        .unwrap();
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--present direct") && err.contains("--scale 0.5"),
        "{err}"
    );
}

#[test]
fn the_panel_draws_over_the_image() {
    let x = Xvfb::start();
    let dir = tempfile::tempdir().unwrap();
    let shot = dir.path().join("panel.png");
    let o = finish(x.view(
        &[
            "--windowed",
            "640x360",
            "--frames",
            "30",
            "--time",
            "1",
            "--paused",
            "--screenshot",
            shot.to_str().unwrap(),
        ],
        &[],
    ));
    assert!(o.status.success(), "{}", text(&o.stderr));
    let img = image::open(&shot).unwrap().to_rgb8();
    // egui's dark panel on the left: grey pixels where the seed's sky and
    // ground would be, and its text in lighter grey.
    let grey = (0..200)
        .flat_map(|x| (40..300).map(move |y| (x, y)))
        .filter(|&(x, y)| {
            let p = img.get_pixel(x, y);
            p[0] == p[1] && p[1] == p[2] && (20..=40).contains(&p[0])
        });
    assert!(grey.count() > 10_000, "no panel in the screenshot");
}

#[test]
fn an_edited_scene_is_reloaded_and_a_broken_edit_keeps_the_last_good_one() {
    let x = Xvfb::start();
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("live.ron");
    let write = |color: &str| {
        std::fs::write(
            &scene,
            format!(
                "Scene(camera: LookAt(eye: (0, 0, 3), target: (0, 0, 0), fov: 60),\n\
                 materials: {{ \"m\": (color: {color}, emission: 1) }},\n\
                 root: Material(name: \"m\", of: Sphere(radius: 1)))\n"
            ),
        )
        .unwrap()
    };
    write("(1, 0, 0)");
    let shot = dir.path().join("after.png");
    let child = x.view(
        &[
            scene.to_str().unwrap(),
            "--windowed",
            "160x90",
            "--no-panel",
            "--exit-after-reloads",
            "1",
            "--screenshot",
            shot.to_str().unwrap(),
        ],
        &[],
    );
    std::thread::sleep(Duration::from_secs(3));
    std::fs::write(&scene, "Scene(\n  root: Sphere(radius: -1),\n)\n").unwrap();
    std::thread::sleep(Duration::from_secs(2));
    write("(0, 1, 0)");
    let start = Instant::now();
    let mut child = child;
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if start.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("the viewer did not pick up the edit");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let o = finish(child);
    let err = text(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("reload failed") && err.contains("live.ron:2:9: Sphere: radius"),
        "{err}"
    );
    let img = image::open(&shot).unwrap().to_rgb8();
    let centre = img.get_pixel(80, 45);
    assert!(
        centre[1] > 150 && centre[0] < 80,
        "the new (green) scene is not on screen: {centre:?}"
    );
}

/// 3000 frames with the panel shown (so with egui and the timestamp
/// queries), on each path to the window: resident memory after the first
/// 300 may grow by less than 2 MB. Measured on lavapipe under Xvfb: 20 KB
/// (123228 -> 123248 KiB) written directly, about as little blitted.
#[test]
fn thousands_of_frames_in_flat_memory() {
    let x = Xvfb::start();
    for path in ["direct", "blit"] {
        let o = finish(x.view(
            &[
                "--present",
                path,
                "--windowed",
                "96x54",
                "--frames",
                "3000",
                "--vsync",
                "off",
                "--report",
            ],
            &[("MARCHER_VALIDATION", "0")],
        ));
        let out = text(&o.stdout);
        assert!(o.status.success(), "{path}: {}", text(&o.stderr));
        // "resident memory: A KiB after 300 frames, B KiB after 3000 frames"
        let memory = out
            .lines()
            .find(|l| l.starts_with("resident memory"))
            .unwrap_or_else(|| panic!("{path}: no memory report: {out}"));
        let nums: Vec<u64> = memory
            .split(|c: char| !c.is_ascii_digit())
            .filter_map(|s| s.parse().ok())
            .collect();
        let (a, b) = (nums[0], nums[2]);
        println!("{path}: resident memory after warm-up {a} KiB, after 3000 frames {b} KiB");
        assert!(b < a + 2048, "{path}: grew from {a} KiB to {b} KiB: {out}");
    }
}

/// A frame that runs past the frame timeout in the viewer: one clear line,
/// exit code 1, promptly (no wait on the abandoned device, no hang).
#[test]
fn a_frame_past_the_timeout_ends_the_viewer_with_one_line() {
    let x = Xvfb::start();
    let start = Instant::now();
    let o = finish(x.view(
        &["--windowed", "1000x700", "--frames", "30", "--no-panel"],
        &[
            ("MARCHER_FRAME_TIMEOUT", "0.1"),
            ("MARCHER_VALIDATION", "0"),
        ],
    ));
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("did not finish a frame within 0.1 s"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        start.elapsed() < Duration::from_secs(30),
        "{:?}",
        start.elapsed()
    );
}

/// The viewer's window once it shows, focused for the keys to come. With
/// the whole suite running on two cores a start can take a while; a viewer
/// that ended instead fails at once, with what it said.
fn focused_window(display: &str, viewer: &mut Child) -> String {
    let start = Instant::now();
    let window = loop {
        let found = xdotool(display, &["search", "--name", "marcher"]);
        if let Some(id) = found.split_whitespace().next() {
            break id.to_string();
        }
        if let Ok(Some(status)) = viewer.try_wait() {
            let mut err = String::new();
            if let Some(mut e) = viewer.stderr.take() {
                let _ = std::io::Read::read_to_string(&mut e, &mut err);
            }
            panic!("the viewer ended ({status}) before its window showed: {err}");
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no window after {:?}",
            start.elapsed()
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    xdotool(display, &["windowfocus", "--sync", &window]);
    std::thread::sleep(Duration::from_millis(500));
    window
}

/// xdotool, typing and dragging into the window through XTEST.
fn xdotool(display: &str, args: &[&str]) -> String {
    let o = Command::new("xdotool")
        .args(args)
        .env("DISPLAY", display)
        .output()
        .expect("xdotool (Debian package xdotool; scripts/setup.sh installs it)");
    text(&o.stdout)
}

/// Presses F12 and waits for the screenshot it writes into `dir`.
fn f12(display: &str, dir: &Path) -> image::RgbImage {
    let count = || {
        std::fs::read_dir(dir)
            .unwrap()
            .filter(|e| {
                let name = e.as_ref().unwrap().file_name();
                let name = name.to_string_lossy();
                name.starts_with("screenshot-") && name.ends_with(".png")
            })
            .count()
    };
    let before = count();
    xdotool(display, &["key", "F12"]);
    let start = Instant::now();
    while count() == before {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "F12 wrote nothing"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let mut newest: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().contains("screenshot-"))
        .collect();
    newest.sort_by_key(|p| std::fs::metadata(p).unwrap().modified().unwrap());
    image::open(newest.last().unwrap()).unwrap().to_rgb8()
}

/// Mean brightness of a rectangle.
fn brightness(img: &image::RgbImage, x0: u32, x1: u32) -> f32 {
    let mut sum = 0.0;
    let mut n = 0.0;
    for y in 0..img.height() {
        for x in x0..x1 {
            let p = img.get_pixel(x, y);
            sum += f32::from(p[0]) + f32::from(p[1]) + f32::from(p[2]);
            n += 3.0;
        }
    }
    sum / n
}

/// The controls a person uses, driven by xdotool: a drag on the panel's
/// ambient slider brightens the scene, the fly camera moves with W and R
/// brings the scene's camera back, F12 writes a screenshot into the
/// working folder, Tab hides the panel, Space starts time (the picture then
/// moves, where paused it did not), and Esc quits.
#[test]
fn keys_and_the_mouse_drive_the_viewer() {
    let x = Xvfb::start();
    let dir = tempfile::tempdir().unwrap();
    // A copy, so that a click on the panel's save button saves beside it,
    // not beside the repository's seed.
    let (mut child, _) = x.view_seed_copy(
        dir.path(),
        &[
            "--windowed",
            "640x360",
            "--frames",
            "1000000",
            "--time",
            "1",
            "--paused",
        ],
    );
    let d = x.display.as_str();
    let window = focused_window(d, &mut child);

    // The panel's times show after the first second of frames, moving what
    // is below them down: the drag waits for them.
    std::thread::sleep(Duration::from_millis(1500));
    let before = f12(d, dir.path());
    // The ambient slider (0.2 of 0..1) sits at y = 302 in the panel, below
    // the three passes' times (background, primary, composite) once they
    // show; drag its handle to the right end.
    // A pause after each step, so that egui sees them in separate frames.
    let pause = || std::thread::sleep(Duration::from_millis(300));
    xdotool(d, &["mousemove", "--window", &window, "30", "302"]);
    pause();
    xdotool(d, &["mousedown", "1"]);
    pause();
    xdotool(d, &["mousemove", "--window", &window, "70", "302"]);
    pause();
    xdotool(d, &["mousemove", "--window", &window, "120", "302"]);
    pause();
    xdotool(d, &["mouseup", "1"]);
    std::thread::sleep(Duration::from_millis(500));
    let brighter = f12(d, dir.path());
    // The scene, right of the panel.
    let (b0, b1) = (
        brightness(&before, 320, 640),
        brightness(&brighter, 320, 640),
    );
    assert!(b1 > b0 + 5.0, "ambient up: scene brightness {b0} -> {b1}");

    // The free camera: the panel's "fly" radio (y = 212, the times shown),
    // then W held down moves it;
    // R puts the scene's camera back (time is paused, so exactly).
    let scene_part = |a: &image::RgbImage, b: &image::RgbImage| {
        let crop = |i: &image::RgbImage| image::imageops::crop_imm(i, 320, 0, 320, 360).to_image();
        mean_and_p99(&crop(a), &crop(b)).0
    };
    xdotool(d, &["mousemove", "--window", &window, "125", "212"]);
    pause();
    xdotool(d, &["click", "1"]);
    pause();
    xdotool(d, &["keydown", "w"]);
    std::thread::sleep(Duration::from_millis(800));
    xdotool(d, &["keyup", "w"]);
    pause();
    let flown = f12(d, dir.path());
    let moved = scene_part(&brighter, &flown);
    assert!(
        moved > 1.0,
        "W in fly mode did not move the camera: {moved}"
    );
    xdotool(d, &["key", "r"]);
    pause();
    let back = f12(d, dir.path());
    let off = scene_part(&brighter, &back);
    assert!(off < 0.01, "R did not restore the scene's camera: {off}");

    xdotool(d, &["key", "Tab"]);
    std::thread::sleep(Duration::from_millis(500));
    let hidden = f12(d, dir.path());
    let grey = |img: &image::RgbImage| {
        (0..200)
            .flat_map(|x| (40..300).map(move |y| (x, y)))
            .filter(|&(x, y)| {
                let p = img.get_pixel(x, y);
                p[0] == p[1] && p[1] == p[2] && (20..=40).contains(&p[0])
            })
            .count()
    };
    assert!(grey(&brighter) > 10_000, "no panel before Tab");
    assert!(grey(&hidden) < 1_000, "the panel still shows after Tab");
    let still = f12(d, dir.path());
    let (mean, _) = mean_and_p99(&hidden, &still);
    assert!(mean < 0.01, "paused, yet the picture moved: {mean}");

    xdotool(d, &["key", "space"]);
    std::thread::sleep(Duration::from_millis(1500));
    let moved = f12(d, dir.path());
    let (mean, _) = mean_and_p99(&still, &moved);
    assert!(
        mean > 1.0,
        "time started, yet the picture did not move: {mean}"
    );

    xdotool(d, &["key", "Escape"]);
    let start = Instant::now();
    let o = finish(child);
    assert!(start.elapsed() < Duration::from_secs(30));
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(!text(&o.stderr).contains("panicked"), "{}", text(&o.stderr));
}

/// W in the fly camera moves the eye along the view direction, not only
/// somewhere: `--report` prints where the eye ended up, to compare with
/// where the scene's camera was (time is paused, so it stays put).
#[test]
fn w_flies_the_eye_forward_along_the_view() {
    let x = Xvfb::start();
    let mut child = x.view(
        &[
            "--windowed",
            "320x180",
            "--camera",
            "fly",
            "--time",
            "1",
            "--paused",
            "--no-panel",
            "--report",
        ],
        &[("MARCHER_VALIDATION", "0")],
    );
    let d = x.display.as_str();
    focused_window(d, &mut child);
    xdotool(d, &["keydown", "w"]);
    std::thread::sleep(Duration::from_millis(800));
    xdotool(d, &["keyup", "w"]);
    std::thread::sleep(Duration::from_millis(300));
    xdotool(d, &["key", "Escape"]);
    let o = finish(child);
    let out = text(&o.stdout);
    assert!(o.status.success(), "{}", text(&o.stderr));
    // "camera: eye (x, y, z), looking along (x, y, z)"
    let line = out
        .lines()
        .find(|l| l.starts_with("camera: eye"))
        .unwrap_or_else(|| panic!("no camera in the report: {out}"));
    let nums: Vec<f32> = line
        .split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-' || c == 'e'))
        .filter_map(|s| s.parse().ok())
        .collect();
    assert_eq!(nums.len(), 6, "{line}");
    let eye = glam::Vec3::from_slice(&nums[0..3]);
    let forward = glam::Vec3::from_slice(&nums[3..6]);
    let start = marcher::scene::Scene::seed().view(1.0);
    assert!(
        (forward - start.forward).length() < 1e-4,
        "the view turned: {line}"
    );
    let moved = eye - start.eye.as_vec3();
    assert!(moved.length() > 0.5, "W moved the eye by only {moved:?}");
    assert!(
        moved.normalize().dot(start.forward) > 0.999,
        "W moved the eye by {moved:?}, not along the view {:?}",
        start.forward
    );
    // The camera again as a `LookAt` to paste: a scene with it has the view.
    let look = out
        .lines()
        .find(|l| l.starts_with("camera: LookAt("))
        .unwrap_or_else(|| panic!("no LookAt in the report: {out}"));
    let scene = marcher::scene::Scene::from_source(
        &format!("Scene({look} root: Sphere(radius: 1))"),
        std::path::Path::new("pasted.ron"),
    )
    .unwrap_or_else(|e| panic!("{look}: {e}"));
    let pasted = scene.view(0.0);
    assert!(
        (pasted.forward - forward).length() < 1e-3
            && (pasted.eye.as_vec3() - eye).length() < 1e-3
            && (pasted.tan_half_fov - start.tan_half_fov).abs() < 1e-3,
        "{look} is another view"
    );
}

/// The last frame of a short fullscreen run (no --windowed) on an Xvfb
/// screen of this size.
fn fullscreen_shot(screen: &str, args: &[&str]) -> image::RgbImage {
    let x = Xvfb::with_screen(screen);
    let dir = tempfile::tempdir().unwrap();
    let shot = dir.path().join("full.png");
    let mut all = vec!["--frames", "3", "--screenshot", shot.to_str().unwrap()];
    all.extend_from_slice(args);
    let o = finish(x.view(&all, &[("MARCHER_VALIDATION", "0")]));
    assert!(o.status.success(), "{}", text(&o.stderr));
    image::open(&shot).unwrap().to_rgb8()
}

/// Without --windowed the viewer covers the screen (with no window manager
/// under Xvfb, fullscreen is only a request, so the window is also made
/// the monitor's size).
#[test]
fn fullscreen_by_default_covers_the_screen() {
    let img = fullscreen_shot(
        "1024x768x24",
        &["--scale", "0.25", "--time", "1", "--paused", "--no-panel"],
    );
    assert_eq!(img.dimensions(), (1024, 768));
    // What is on screen is the scene: the headless render at the render
    // size (a quarter of the screen), scaled up the same way.
    let dir = tempfile::tempdir().unwrap();
    let headless = dir.path().join("headless.png");
    let o = Command::new(env!("CARGO_BIN_EXE_marcher"))
        .args([
            "render", "--width", "256", "--height", "192", "--time", "1", "-o",
        ])
        .arg(&headless)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    let small = image::open(&headless).unwrap().to_rgb8();
    let up = image::imageops::resize(&small, 1024, 768, image::imageops::FilterType::Triangle);
    let (mean, p99) = mean_and_p99(&img, &up);
    assert!(
        mean <= 2.0 && p99 <= 24.0,
        "the screen against the scaled-up headless render: mean {mean}, p99 {p99}"
    );
}

/// A screen with more pixels than lavapipe has buffers for (4096x2304 is
/// 9.4 million; its largest storage buffer holds 8.4 at 16 bytes each): the
/// viewer renders at the largest size that fits and scales it up, where it
/// would otherwise refuse to start.
#[test]
fn a_screen_beyond_the_devices_buffers_renders_smaller() {
    let img = fullscreen_shot("4096x2304x24", &["--no-panel"]);
    assert_eq!(img.dimensions(), (4096, 2304));
    assert!(img.pixels().filter(|p| p[0] > 150 && p[1] < 60).count() > 5000);
}

#[test]
fn no_display_is_one_clear_line() {
    let o = Command::new(env!("CARGO_BIN_EXE_marcher"))
        .args(["view", "--windowed", "64x36", "--frames", "1"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("no display"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}

/// A window no screen or device makes (a side past 16384, or past 67
/// million pixels) is bad input: exit 2, one line, before any window or
/// display is looked for (there is none here). Once it panicked or ran out
/// of device memory.
#[test]
fn an_impossible_window_size_is_refused_before_any_window() {
    for (size, needle) in [
        ("65536x36", "a side over 16384"),
        ("32768x32768", "a side over 16384"),
        ("16384x16384", "at most 67 million"),
        ("0x36", "empty"),
    ] {
        for flag in ["--windowed", "--resize-at"] {
            let value = if flag == "--resize-at" {
                format!("3:{size}")
            } else {
                size.to_string()
            };
            let o = Command::new(env!("CARGO_BIN_EXE_marcher"))
                .args(["view", flag, &value, "--frames", "1"])
                .env_remove("DISPLAY")
                .env_remove("WAYLAND_DISPLAY")
                .output()
                .unwrap();
            let err = text(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{flag} {size}: {err}");
            assert!(err.contains(needle), "{flag} {size}: {err}");
            assert!(!err.contains("display"), "{flag} {size}: {err}");
        }
    }
}

/// The error view, on its key: X pauses the view and renders a converged
/// reference of it in the background; the window then shows FLIP's heatmap
/// of each frame against it (magma: black where nothing differs, so the
/// seed's grey sky goes dark) and `--report` the last mean FLIP. A coarse
/// hit epsilon shows more error there than the scene's own.
#[test]
fn the_error_view_shows_flip_against_a_reference() {
    use std::io::BufRead as _;
    let x = Xvfb::start();
    let d = x.display.as_str();
    let dir = tempfile::tempdir().unwrap();
    let mut flips = Vec::new();
    for epsilon in ["0.001", "0.1"] {
        let scene = dir.path().join(format!("eps{epsilon}.ron"));
        std::fs::write(
            &scene,
            marcher::scene::SEED_SOURCE
                .replace("hit_epsilon: 0.001", &format!("hit_epsilon: {epsilon}")),
        )
        .unwrap();
        let mut child = Command::new(env!("CARGO_BIN_EXE_marcher"))
            .current_dir(dir.path())
            .arg("view")
            .arg(&scene)
            .args([
                "--windowed",
                "480x270",
                "--frames",
                "1000000",
                "--time",
                "1",
                "--paused",
                "--report",
            ])
            .env("DISPLAY", d)
            .env_remove("WAYLAND_DISPLAY")
            .env("MARCHER_VALIDATION", "0")
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let window = focused_window(d, &mut child);
        std::thread::sleep(Duration::from_millis(800));
        let plain = f12(d, dir.path());
        xdotool(d, &["windowfocus", "--sync", &window]);
        xdotool(d, &["key", "x"]);
        let mut out = std::io::BufReader::new(child.stdout.take().unwrap()).lines();
        let mut said = String::new();
        for line in out.by_ref() {
            let line = line.unwrap();
            said.push_str(&line);
            said.push('\n');
            if line.contains("error view: the reference is ready") {
                break;
            }
        }
        assert!(said.contains("the reference is ready"), "{said}");
        std::thread::sleep(Duration::from_millis(1500));
        let heat = f12(d, dir.path());
        xdotool(d, &["key", "Escape"]);
        for line in out {
            said.push_str(&line.unwrap());
            said.push('\n');
        }
        let status = child.wait().unwrap();
        assert!(status.success(), "{said}");
        // Right of the panel: the scene, then its heatmap.
        let (lit, dark) = (brightness(&plain, 300, 480), brightness(&heat, 300, 480));
        if let Some(keep) = std::env::var_os("MARCHER_KEEP_SHOTS") {
            heat.save(std::path::Path::new(&keep).join(format!("heat-{epsilon}.png")))
                .unwrap();
            plain
                .save(std::path::Path::new(&keep).join(format!("plain-{epsilon}.png")))
                .unwrap();
        }
        // The scene's own epsilon leaves little error: mostly black. The
        // coarse one lights its sponges' edges up, but it is no picture of
        // the scene either.
        if epsilon == "0.001" {
            assert!(
                lit > 40.0 && dark < 0.4 * lit,
                "brightness {lit} -> {dark}: {said}"
            );
        }
        let crop = |i: &image::RgbImage| image::imageops::crop_imm(i, 300, 0, 180, 270).to_image();
        let (changed, _) = mean_and_p99(&crop(&plain), &crop(&heat));
        assert!(
            changed > 10.0,
            "epsilon {epsilon}: the window still shows the scene ({changed})"
        );
        let flip: f64 = said
            .lines()
            .find_map(|l| l.strip_prefix("error view: FLIP "))
            .and_then(|rest| rest.split_whitespace().next())
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("no FLIP in the report: {said}"));
        flips.push(flip);
    }
    assert!(
        flips[0] > 0.0 && flips[1] > 2.0 * flips[0],
        "FLIP {flips:?}"
    );
}

/// Ctrl+S writes the scene as tuned to a new file beside it, never over
/// one there: the flown camera as a `LookAt`, the rest of the file's text
/// as it was; rendered headless, the saved scene is the view on screen.
#[test]
fn ctrl_s_saves_what_is_on_screen_to_a_new_file() {
    let x = Xvfb::start();
    let dir = tempfile::tempdir().unwrap();
    let original =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/seed.ron")).unwrap();
    // Someone's file under the first name a save would take.
    std::fs::write(dir.path().join("seed-tuned.ron"), "mine").unwrap();
    let (mut child, scene) = x.view_seed_copy(
        dir.path(),
        &[
            "--windowed",
            "320x180",
            "--camera",
            "fly",
            "--time",
            "1",
            "--paused",
            "--no-panel",
        ],
    );
    let d = x.display.as_str();
    focused_window(d, &mut child);
    xdotool(d, &["keydown", "w"]);
    std::thread::sleep(Duration::from_millis(800));
    xdotool(d, &["keyup", "w"]);
    std::thread::sleep(Duration::from_millis(300));
    let shown = f12(d, dir.path());
    let saved = dir.path().join("seed-tuned-2.ron");
    xdotool(d, &["key", "ctrl+s"]);
    let start = Instant::now();
    while !saved.exists() {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "Ctrl+S wrote nothing"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    // S alone moves the camera back; with Control it must not have.
    std::thread::sleep(Duration::from_millis(300));
    xdotool(d, &["key", "Escape"]);
    let o = finish(child);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(out.contains("seed-tuned-2.ron"), "{out}");
    assert_eq!(
        std::fs::read_to_string(dir.path().join("seed-tuned.ron")).unwrap(),
        "mine"
    );
    let written = std::fs::read_to_string(&saved).unwrap();
    // The camera now a LookAt; the tree, its comments and the settings
    // not tuned as the file had them.
    assert!(written.contains("camera: LookAt("), "{written}");
    let tree = &original[original.find("    lights:").unwrap()..];
    assert!(written.ends_with(tree), "{written}");
    let rendered = dir.path().join("saved.png");
    let o = Command::new(env!("CARGO_BIN_EXE_marcher"))
        .args([
            "render", "--width", "320", "--height", "180", "--time", "1", "-o",
        ])
        .arg(&rendered)
        .arg(&saved)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    let rendered = image::open(&rendered).unwrap().to_rgb8();
    let (mean, p99) = mean_and_p99(&shown, &rendered);
    assert!(
        mean <= 1.0 && p99 <= 8.0,
        "the saved scene against the view on screen: mean {mean}, p99 {p99}"
    );
    // And the view moved: the start's camera would not match.
    let o = Command::new(env!("CARGO_BIN_EXE_marcher"))
        .args([
            "render", "--width", "320", "--height", "180", "--time", "1", "-o",
        ])
        .arg(dir.path().join("start.png"))
        .arg(&scene)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    let before = image::open(dir.path().join("start.png")).unwrap().to_rgb8();
    let (moved, _) = mean_and_p99(&shown, &before);
    assert!(moved > 2.0, "W did not move the view (mean {moved})");
}

/// The panel's light and material controls drive the picture, and what
/// they tuned is what Ctrl+S writes.
#[test]
fn tuned_lights_and_materials_are_saved() {
    let x = Xvfb::start();
    let dir = tempfile::tempdir().unwrap();
    let (mut child, scene) = x.view_seed_copy(
        dir.path(),
        &["--windowed", "640x600", "--time", "1", "--paused"],
    );
    let d = x.display.as_str();
    let window = focused_window(d, &mut child);
    // The passes' times show after a second and move what is below them.
    std::thread::sleep(Duration::from_millis(1500));
    let before = f12(d, dir.path());
    let pause = || std::thread::sleep(Duration::from_millis(300));
    let drag = |y: &str, from: &str, to: &str| {
        xdotool(d, &["mousemove", "--window", &window, from, y]);
        pause();
        xdotool(d, &["mousedown", "1"]);
        pause();
        xdotool(d, &["mousemove", "--window", &window, to, y]);
        pause();
        xdotool(d, &["mouseup", "1"]);
        pause();
    };
    // The point light's intensity (1 of a log scale to 8) at y = 413,
    // then the ground's reflectivity (0) at y = 482, both to the right.
    drag("413", "122", "150");
    drag("482", "13", "60");
    std::thread::sleep(Duration::from_millis(500));
    let after = f12(d, dir.path());
    let (b0, b1) = (brightness(&before, 320, 640), brightness(&after, 320, 640));
    assert!(
        b1 > b0 + 5.0,
        "a brighter light: scene brightness {b0} -> {b1}"
    );
    xdotool(d, &["key", "ctrl+s"]);
    let saved = dir.path().join("seed-tuned.ron");
    let start = Instant::now();
    while !saved.exists() {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "Ctrl+S wrote nothing"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    xdotool(d, &["key", "Escape"]);
    let o = finish(child);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let tuned = marcher::scene::Scene::load(&saved).unwrap();
    let seed = marcher::scene::Scene::load(&scene).unwrap();
    let marcher::scene::types::Light::Point { intensity, .. } = tuned.file.lights[0] else {
        panic!("{:?}", tuned.file.lights)
    };
    assert!(intensity > 1.5, "intensity {intensity}");
    let ground = tuned.file.materials["ground"].reflectivity;
    assert!(ground > 0.2, "ground reflects {ground}");
    // Nothing else tuned: the same camera, tree and other settings.
    let mut expected = seed.file.clone();
    expected.lights = tuned.file.lights.clone();
    expected.materials.get_mut("ground").unwrap().reflectivity = ground;
    assert_eq!(tuned.file, expected);
}
