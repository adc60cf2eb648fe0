//! The profiler, the sweep and the bench: per-pass times that add up, the
//! reference that has no error against itself, coarse settings that show
//! their error, an evaluation counter that agrees with the CPU, ratios that
//! follow from what they divide, and outputs that parse.

use crate::common;
use marcher::render::FromScene;

use marcher::render::Params;
use std::process::Command;

use glam::Vec3;
use marcher::profile::metrics::compare;
use marcher::profile::sweep;
use marcher::render::{CompiledScene, Renderer, DEFAULT_WORKGROUP};
use marcher::scene::Scene;

use common::marcher;

#[test]
fn profile_json_lists_the_scenes_passes_and_they_add_up() {
    let o = marcher(&[
        "profile", "--width", "64", "--height", "36", "--frames", "1", "--warmup", "0", "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let passes: Vec<&str> = v["passes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert_eq!(passes, ["background", "primary", "composite"]);
    let sum: f64 = v["passes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["ms"]["median"].as_f64().unwrap())
        .sum();
    let total = v["total_ms"]["median"].as_f64().unwrap();
    for p in v["passes"].as_array().unwrap() {
        assert!(p["ms"]["min"].as_f64().unwrap() > 0.0, "{p}");
    }
    assert!(
        sum <= total * (1.0 + 1e-9),
        "passes {sum} ms exceed the frame's {total} ms"
    );
    assert!(v["evals_per_pixel_mean"].as_f64().unwrap() > 1.0);
    assert!(v["primary_rays_per_second"].as_f64().unwrap() > 0.0);
}

#[test]
fn bench_sets_plain_beside_fast_and_its_ratios_follow_from_them() {
    let o = marcher(&[
        "bench",
        "scenes/seed.ron",
        "--width",
        "64",
        "--height",
        "36",
        "--rounds",
        "2",
        "--frames",
        "1",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(!v["device"].as_str().unwrap().is_empty());
    let sc = &v["scenes"][0];
    let (plain, fast) = (&sc["plain"], &sc["fast"]);
    assert_eq!(plain["method"], "Plain");
    assert_eq!(fast["method"], "Fast");
    let names = |run: &serde_json::Value| -> Vec<String> {
        run["passes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p[0].as_str().unwrap().to_string())
            .collect()
    };
    // Only the fast method cuts rays to bounds, and so has empty tiles.
    assert_eq!(names(plain), ["primary", "composite"]);
    assert_eq!(names(fast), ["background", "primary", "composite"]);
    let total = |run: &serde_json::Value| run["total_ms"]["median"].as_f64().unwrap();
    let evals = |run: &serde_json::Value| run["evals_per_pixel"].as_f64().unwrap();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
    assert!(close(
        sc["time_ratio"].as_f64().unwrap(),
        total(fast) / total(plain)
    ));
    assert!(close(
        sc["evals_ratio"].as_f64().unwrap(),
        evals(fast) / evals(plain)
    ));
    // The floor: the passes no marching method changes (here the
    // background: the composite marches the shadow rays), over plain's
    // total.
    let unmarched: f64 = fast["passes"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| matches!(p[0].as_str(), Some("background")))
        .map(|p| p[1].as_f64().unwrap())
        .sum();
    let floor = sc["time_ratio_floor"].as_f64().unwrap();
    assert!(close(floor, unmarched / total(plain)), "{floor}");
    assert!(floor > 0.0 && floor < sc["time_ratio"].as_f64().unwrap());
    // The seed's rays cut to its bounds: under a third of plain's
    // evaluations, at plain's accuracy.
    assert!(
        evals(fast) < evals(plain) / 3.0,
        "{} {}",
        evals(fast),
        evals(plain)
    );
    let psnr = |run: &serde_json::Value| run["error"]["psnr_db"].as_f64().unwrap();
    let hit_miss = |run: &serde_json::Value| run["error"]["hit_miss"].as_f64().unwrap();
    assert!(psnr(plain) > 20.0 && psnr(fast) >= psnr(plain) - 0.1);
    assert!(hit_miss(fast) <= hit_miss(plain) + 1e-3);
}

#[test]
fn a_scene_without_shadows_shows_no_shadow_pass() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("plain.ron");
    std::fs::write(&path, "Scene(root: Sphere(radius: 1))").unwrap();
    let o = marcher(&[
        "profile",
        path.to_str().unwrap(),
        "--width",
        "32",
        "--height",
        "18",
        "--frames",
        "2",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let passes: Vec<&str> = v["passes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert_eq!(passes, ["background", "primary", "composite"]);
    // And the table form names the passes too.
    let o = marcher(&[
        "profile",
        path.to_str().unwrap(),
        "--width",
        "32",
        "--height",
        "18",
        "--frames",
        "2",
    ]);
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(
        table.contains("primary")
            && table.contains("composite")
            && !table.lines().any(|l| l.starts_with("shadow")),
        "{table}"
    );
}

#[test]
fn every_frame_s_passes_fit_in_its_total() {
    let device = common::device();
    for name in ["mirrors", "csg"] {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenes/{name}.ron"));
        let scene = Scene::load(&path).unwrap();
        let mut r = Renderer::new(
            &device,
            &CompiledScene::new(&scene).unwrap(),
            [48, 27],
            DEFAULT_WORKGROUP,
        )
        .unwrap();
        let f = r.frame(&Params::from_scene(&scene, 1.0)).unwrap();
        let names: Vec<&str> = f.passes.iter().map(|p| p.name).collect();
        assert_eq!(names, marcher::render::pass_names(&scene));
        let sum: f64 = f.passes.iter().map(|p| p.ms).sum();
        assert!(f.passes.iter().all(|p| p.ms > 0.0));
        assert!(
            sum <= f.gpu_ms.unwrap() + 1e-9,
            "{name}: {sum} > {:?}",
            f.gpu_ms
        );
    }
}

#[test]
fn the_reference_has_no_error_and_coarse_settings_do() {
    let device = common::device();
    let (w, h) = (96, 54);
    let seed = Scene::seed();
    let reference = sweep::reference(&seed);
    let r1 = common::instrumented(&device, &reference, w, h);
    let r2 = common::instrumented(&device, &reference, w, h);
    let none = compare(&r2, &r1);
    assert!(
        none.psnr_db.is_infinite()
            && none.mean_error == 0.0
            && none.hit_miss == 0.0
            && none.depth_error == 0.0
    );

    let baseline = compare(&common::instrumented(&device, &seed, w, h), &r1);
    let coarse_scene = sweep::Knob::Steps.apply(
        &sweep::Knob::Epsilon.apply(&seed, sweep::Value::Number(0.1)),
        sweep::Value::Number(16.0),
    );
    let coarse = compare(&common::instrumented(&device, &coarse_scene, w, h), &r1);
    assert!(
        coarse.mean_error > 1.5 * baseline.mean_error && coarse.psnr_db < baseline.psnr_db - 3.0,
        "coarse {coarse:?} against the default {baseline:?}"
    );
    assert!(coarse.depth_error > 10.0 * baseline.depth_error);
    // Not the hit/miss share: the reference's rays are four times longer,
    // and most of the default's disagreement is the far floor beyond its
    // ray length; 16 steps run out on that floor at grazing angles, within
    // two pixels of it, and are shaded as the floor they reach.
}

/// A plane facing the camera at distance 5: along a ray at angle θ to its
/// normal each step leaves (1 - cos θ) of the gap, so the march takes
/// n = the first step with 5 (1 - cos θ)^n below the epsilon. Replayed on
/// the CPU in f32 with the shader's own arithmetic, plus the 4 evaluations
/// of the tetrahedral normal and the 1 of the composite's material lookup.
/// Plain sphere tracing (the fast method would start each ray at the plane).
#[test]
fn the_evaluation_counter_agrees_with_the_cpu() {
    let scene = common::scene(
        "Scene(camera: LookAt(eye: (0, 0, 5), target: (0, 0, 0), fov: 90), \
         march: (method: Plain, max_steps: 500, max_distance: 100, hit_epsilon: 0.001), \
         root: Plane(normal: (0, 0, 1), offset: 0))",
    );
    let device = common::device();
    let (w, h) = (40, 24);
    let f = common::instrumented(&device, &scene, w, h);
    let evals = f.evals.unwrap();
    let view = scene.view(1.0);
    let (mut exact, mut off_by_one) = (0, 0);
    for y in 0..h {
        for x in 0..w {
            let uv_x = (2.0 * (x as f32 + 0.5) - w as f32) / w as f32;
            let uv_y = -((2.0 * (y as f32 + 0.5) - h as f32) / w as f32);
            let rd = (view.forward + view.tan_half_fov * (uv_x * view.right + uv_y * view.up))
                .normalize();
            let (mut t, mut steps) = (0.0f32, 0u32);
            loop {
                let p: Vec3 = view.eye.as_vec3() + rd * t;
                let d = p.z;
                steps += 1;
                if d < 0.001 {
                    break;
                }
                t += d;
            }
            let want = steps + 4 + 1;
            let got = evals[(y * w + x) as usize];
            if got == want {
                exact += 1;
            } else if got.abs_diff(want) == 1 {
                off_by_one += 1; // the last step's rounding, f32 on both sides
            } else {
                panic!("pixel {x},{y}: counted {got}, the CPU {want}");
            }
        }
    }
    assert!(
        exact >= (w * h * 95 / 100) as usize,
        "{exact} exact, {off_by_one} off by one"
    );
}

#[test]
fn the_sweep_writes_a_csv_a_table_and_a_plot_that_parse() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sw");
    let o = marcher(&[
        "sweep",
        "--out",
        out.to_str().unwrap(),
        "--width",
        "48",
        "--height",
        "27",
        "--frames",
        "1",
        "--rounds",
        "2",
        "--max-rounds",
        "2",
        "--values",
        "epsilon=0.1,0.01",
        "--range",
        "steps=16..64",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    assert_eq!(
        &header[..9],
        [
            "knob",
            "value",
            "knob_reference",
            "total_ms",
            "time_ratio",
            "time_ratio_low",
            "time_ratio_high",
            "rounds",
            "within_noise"
        ]
    );
    for column in [
        "composite_ms",
        "evals_per_pixel",
        "knob_ref_flip",
        "knob_ref_psnr_db",
        "all_ref_flip",
        "all_ref_psnr_db",
        "all_ref_hit_miss",
    ] {
        assert!(header.contains(&column), "no {column} in {header:?}");
    }
    // reference, baseline, 2 epsilons, and 16..64 in six log steps rounded: 16,21,28,36,48,64.
    assert_eq!(lines.len(), 1 + 2 + 2 + 6, "{csv}");
    for line in &lines[1..] {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells.len(), header.len(), "{line}");
        for (name, c) in header.iter().zip(&cells).skip(3) {
            // The knob's own columns are empty for the reference and the
            // baseline; the reference has no interval (timed apart).
            let empty_ok = name.starts_with("knob_ref")
                || (line.starts_with("reference,") && name.starts_with("time_ratio_"))
                || (line.starts_with("reference,") && *name == "within_noise");
            let ok = c.parse::<f64>().is_ok()
                || *c == "inf"
                || *c == "true"
                || *c == "false"
                || (c.is_empty() && empty_ok);
            assert!(ok, "`{c}` for {name} in {line}");
        }
    }
    assert!(lines[1].starts_with("reference,"));
    assert!(
        lines[3].starts_with("epsilon,0.1,epsilon=0.00001,"),
        "{}",
        lines[3]
    );
    let md = std::fs::read_to_string(out.join("sweep.md")).unwrap();
    assert_eq!(md.lines().filter(|l| l.starts_with('|')).count(), 2 + 10);
    assert!(
        md.contains("| FLIP vs own reference |") && md.contains("| FLIP vs all-knobs reference |")
    );
    for name in ["sweep.png", "sweep-evals.png"] {
        let plot = image::open(out.join(name)).unwrap();
        // Three panels a row: the overall one (two wide) and epsilon, then steps.
        assert_eq!(
            (plot.width(), plot.height()),
            (1320, 56 + 2 * 340),
            "{name}"
        );
        // Not a blank canvas: the plot drew lines in colour.
        assert!(plot
            .to_rgb8()
            .pixels()
            .any(|p| p[0] != p[1] || p[1] != p[2]));
    }
    assert!(out.join("report.html").exists());
    // A second run does not overwrite without --force.
    let o = marcher(&[
        "sweep",
        "--out",
        out.to_str().unwrap(),
        "--knobs",
        "epsilon",
        "--width",
        "8",
        "--height",
        "8",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--force"));
}

#[test]
fn bad_knobs_ranges_and_workgroups_are_named() {
    let cases: [(&[&str], &str); 9] = [
        (
            &["sweep", "--knobs", "epsilonn"],
            "invalid value 'epsilonn' for '--knobs <KNOBS>'",
        ),
        (
            &["sweep", "--values", "epsilonn=1"],
            "there is no knob `epsilonn`; the knobs are epsilon,",
        ),
        (
            &["sweep", "--values", "shadow-method=Soft,Fuzzy"],
            "shadow-method: `Fuzzy` is not a method; they are Hard, Soft, Improved",
        ),
        (&["sweep", "--range", "steps=64..16"], "inverted"),
        (&["sweep", "--range", "steps=16..16"], "empty"),
        (&["sweep", "--values", "epsilon="], "the list is empty"),
        (
            &["sweep", "--values", "epsilon=abc"],
            "`abc` is not a number",
        ),
        (&["sweep", "--knobs", "bounces"], "bounces changes nothing"),
        (
            &["profile", "--workgroup", "64x64"],
            "maxComputeWorkGroupInvocations",
        ),
    ];
    let dir = tempfile::tempdir().unwrap();
    for (args, needle) in cases {
        let o = Command::new(env!("CARGO_BIN_EXE_marcher"))
            .args(args)
            .current_dir(dir.path())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(needle),
            "{args:?}: expected `{needle}` in {err}"
        );
        // Ours are one line; clap's (a name not among the possible values)
        // add the list and a hint.
        if !err.starts_with("error: invalid value") {
            assert_eq!(err.trim().lines().count(), 1, "{err}");
        }
    }
    // A refused sweep makes no folder and writes nothing.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn ctrl_c_keeps_the_rows_done() {
    use std::io::BufRead as _;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sw");
    let mut child = Command::new(env!("CARGO_BIN_EXE_marcher"))
        .args([
            "sweep",
            "--out",
            out.to_str().unwrap(),
            "--width",
            "160",
            "--height",
            "90",
            "--frames",
            "3",
        ])
        .env("RUST_LOG", "info")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Interrupted once two rows are done (the log says so), however fast
    // or loaded the machine is.
    let mut err = String::new();
    let mut total = 0;
    let mut lines = std::io::BufReader::new(child.stderr.take().unwrap()).lines();
    for line in lines.by_ref() {
        let line = line.unwrap();
        err.push_str(&line);
        err.push('\n');
        if let Some(rest) = line.split("sweep row ").nth(1) {
            let (done, of) = rest.split_once(':').unwrap().0.split_once('/').unwrap();
            total = of.parse().unwrap();
            if done == "2" {
                break;
            }
        }
    }
    common::signal(child.id(), "-INT");
    for line in lines {
        err.push_str(&line.unwrap());
        err.push('\n');
    }
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let rows = csv.lines().count() - 1;
    assert!(
        total > 10 && (2..total).contains(&rows),
        "{rows} of {total} rows kept"
    );
    assert!(out.join("sweep.png").exists() && out.join("sweep.md").exists());
}

/// The PSNR's scale, end to end through `compare`: a real render against
/// itself with every channel of every pixel one level off is
/// 10 log10(255^2 / 1) = 48.13 dB, and the other metrics say one level.
#[test]
fn a_one_level_offset_is_48_13_db() {
    let device = common::device();
    let frame = common::instrumented(&device, &Scene::seed(), 48, 27);
    let mut off = frame.clone();
    for (i, v) in off.rgba.iter_mut().enumerate() {
        if i % 4 != 3 {
            *v = if *v < 255 { *v + 1 } else { *v - 1 };
        }
    }
    let m = compare(&off, &frame);
    assert!((m.psnr_db - 48.1308).abs() < 1e-3, "{m:?}");
    assert_eq!((m.mean_error, m.max_error, m.hit_miss), (1.0, 1.0, 0.0));
}

/// One row of the sweep's CSV against a second computation in this test:
/// the reference and the row's setting rendered here (the setting written
/// into the scene's text, not through the sweep's knob code), and the
/// metrics computed here from their pixels and depths.
#[test]
fn a_sweep_row_agrees_with_an_independent_computation() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sw");
    let (w, h) = (48u32, 27u32);
    let o = marcher(&[
        "sweep",
        "--out",
        out.to_str().unwrap(),
        "--width",
        &w.to_string(),
        "--height",
        &h.to_string(),
        "--time",
        "1",
        "--frames",
        "1",
        "--rounds",
        "1",
        "--max-rounds",
        "1",
        "--knobs",
        "epsilon",
        "--values",
        "epsilon=0.05",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let row: Vec<&str> = csv
        .lines()
        .find(|l| l.starts_with("epsilon,0.05,"))
        .unwrap_or_else(|| panic!("no epsilon=0.05 row in {csv}"))
        .split(',')
        .collect();
    let cell = |name: &str| -> f64 {
        let i = header.iter().position(|h| *h == name).unwrap();
        row[i].parse().unwrap()
    };

    let device = common::device();
    let seed = Scene::seed();
    let setting = common::scene(
        &marcher::scene::SEED_SOURCE.replace("hit_epsilon: 0.001", "hit_epsilon: 0.05"),
    );
    assert_ne!(
        setting.file.march, seed.file.march,
        "the edit did not apply"
    );
    let test = common::instrumented(&device, &setting, w, h);
    let reference = common::instrumented(&device, &sweep::reference(&seed), w, h);

    let (mut sq, mut sum, mut max) = (0.0f64, 0.0f64, 0.0f64);
    for (a, b) in test.rgba.chunks(4).zip(reference.rgba.chunks(4)) {
        let d: Vec<f64> = (0..3).map(|k| f64::from(a[k]) - f64::from(b[k])).collect();
        sq += d.iter().map(|x| x * x).sum::<f64>();
        let px = d.iter().map(|x| x.abs()).sum::<f64>() / 3.0;
        sum += px;
        max = max.max(px);
    }
    let n = f64::from(w * h);
    let psnr = 20.0 * 255.0f64.log10() - 10.0 * (sq / (3.0 * n)).log10();
    let (da, db) = (
        test.depth.clone().unwrap(),
        reference.depth.clone().unwrap(),
    );
    let flips = da
        .iter()
        .zip(&db)
        .filter(|(a, b)| (**a < 0.0) != (**b < 0.0))
        .count();
    eprintln!(
        "csv: {row:?}; here: psnr {psnr}, mean {}, max {max}",
        sum / n
    );
    assert!((cell("all_ref_psnr_db") - psnr).abs() < 2e-3, "psnr {psnr}");
    assert!(
        (cell("all_ref_mean_error") - sum / n).abs() < 2e-4,
        "mean {}",
        sum / n
    );
    assert!((cell("all_ref_max_error") - max).abs() < 0.01, "max {max}");
    assert!(
        (cell("all_ref_hit_miss") - flips as f64 / n).abs() < 2e-6,
        "hit/miss {}",
        flips as f64 / n
    );
    // And the setting is measurably worse than the reference.
    assert!(psnr.is_finite() && psnr < 40.0, "psnr {psnr}");

    // FLIP, through the FLIP library here, against the all-knobs reference
    // and against the knob's own: the seed with only its epsilon at 1e-5.
    let flip = common::flip;
    let all = flip(&test, &reference);
    assert!((cell("all_ref_flip") - all).abs() < 1e-5, "FLIP {all}");
    let own_scene = common::scene(
        &marcher::scene::SEED_SOURCE.replace("hit_epsilon: 0.001", "hit_epsilon: 0.00001"),
    );
    let own = flip(&test, &common::instrumented(&device, &own_scene, w, h));
    assert!((cell("knob_ref_flip") - own).abs() < 1e-5, "own FLIP {own}");
    assert!(own > 0.01 && own != all, "own {own}, all {all}");
}

/// `profile --without` names what it left out and sets the scene as written
/// beside it, pass by pass, with the difference and the ratio of the
/// frames: the seed without its shadows has a cheaper composite (which
/// marched them) and fewer evaluations; an effect the scene does not list is refused with the
/// ones it does.
#[test]
fn profile_without_shows_both_and_what_the_effect_costs() {
    let o = marcher(&[
        "profile",
        "--width",
        "64",
        "--height",
        "36",
        "--frames",
        "3",
        "--without",
        "Shadows",
    ]);
    let out = common::stdout(&o);
    assert!(o.status.success(), "{}", common::stderr(&o));
    assert!(
        out.contains("with and without Shadows (3 interleaved rounds"),
        "{out}"
    );
    // The shadow rays are marched in the composite: its row has both
    // times and their difference.
    let composite = out
        .lines()
        .find(|l| l.starts_with("composite "))
        .expect(&out);
    let cols: Vec<&str> = composite.split_whitespace().collect();
    let (with, without, diff): (f64, f64, f64) = (
        cols[1].parse().unwrap(),
        cols[2].parse().unwrap(),
        cols[3].parse().unwrap(),
    );
    assert!((with - without - diff).abs() < 2e-3, "{composite}");
    let evals = out
        .lines()
        .find(|l| l.starts_with("distance evaluations"))
        .expect(&out);
    let n: Vec<f64> = evals
        .split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .filter_map(|w| w.parse().ok())
        .collect();
    assert!(n[0] > n[1], "{evals}");
    assert!(out.contains("the frame with Shadows takes"), "{out}");
    let o = marcher(&[
        "profile",
        "--width",
        "64",
        "--height",
        "36",
        "--without",
        "Fog",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        common::stderr(&o)
            .contains("--without Fog: scenes/seed.ron lists no such effect; it lists"),
        "{}",
        common::stderr(&o)
    );
}
