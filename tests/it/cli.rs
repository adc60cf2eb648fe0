//! The `marcher` binary end to end: what a user runs and what they see when
//! they get it wrong. Every bad input gets one line, exit code 2 (1 for a
//! system without Vulkan), and no file written.

use crate::common;

use std::path::Path;
use std::process::{Command, Output};

use common::{files_in, marcher, marcher_env, stderr, stdout};

/// A clean failure: the code, one line naming the problem, no panic.
fn assert_fails(o: &Output, code: i32, needle: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(code), "stderr: {err}");
    assert!(err.contains(needle), "expected `{needle}` in: {err}");
    assert!(!err.contains("panicked"), "panicked: {err}");
    assert_eq!(err.trim().lines().count(), 1, "more than one line: {err}");
}

#[test]
fn devices_lists_lavapipe_with_timestamps() {
    let o = marcher(&["devices"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    let line = out
        .lines()
        .find(|l| l.contains("llvmpipe"))
        .unwrap_or_else(|| panic!("no lavapipe in: {out}"));
    assert!(
        line.contains("CPU") && line.contains("Vulkan 1.") && line.contains("timestamps yes"),
        "{line}"
    );
}

#[test]
fn render_writes_a_png_and_reports_gpu_time_without_validation_errors() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("seed.png");
    let o = marcher_env(
        &[
            "render",
            "--width",
            "64",
            "--height",
            "36",
            "-o",
            out.to_str().unwrap(),
        ],
        &[("MARCHER_VALIDATION", "1")],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("GPU "), "{}", stdout(&o));
    // The validation layer's messages are logged as errors or warnings.
    assert!(
        !stderr(&o).to_lowercase().contains("vulkan"),
        "{}",
        stderr(&o)
    );
    let img = image::open(&out).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (64, 36));
    assert!(
        img.pixels().any(|p| p[0] > 150 && p[1] < 50),
        "no red sponge in the render"
    );
    assert_eq!(files_in(dir.path()), ["seed.png"]);
}

#[test]
fn existing_files_are_kept_without_force() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("seed.png");
    std::fs::write(&out, b"precious").unwrap();
    let o = marcher(&[
        "render",
        "--width",
        "16",
        "--height",
        "16",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_fails(&o, 2, "--force");
    assert_eq!(std::fs::read(&out).unwrap(), b"precious");
    let o = marcher(&[
        "render",
        "--width",
        "16",
        "--height",
        "16",
        "--force",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(image::open(&out).is_ok());
    assert_eq!(files_in(dir.path()), ["seed.png"]);
}

#[test]
fn sequences_are_numbered_and_move_in_time() {
    let dir = tempfile::tempdir().unwrap();
    let base = dir.path().join("frame.png");
    let o = marcher(&[
        "render",
        "--width",
        "48",
        "--height",
        "27",
        "--frames",
        "3",
        "--fps",
        "4",
        "-o",
        base.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        files_in(dir.path()),
        ["frame_0000.png", "frame_0001.png", "frame_0002.png"]
    );
    let a = image::open(dir.path().join("frame_0000.png"))
        .unwrap()
        .to_rgb8();
    let b = image::open(dir.path().join("frame_0001.png"))
        .unwrap()
        .to_rgb8();
    assert_ne!(
        a.as_raw(),
        b.as_raw(),
        "the camera and light did not move between frames"
    );

    // One existing frame stops the whole sequence before anything is written.
    std::fs::remove_file(dir.path().join("frame_0000.png")).unwrap();
    let o = marcher(&[
        "render",
        "--width",
        "48",
        "--height",
        "27",
        "--frames",
        "3",
        "-o",
        base.to_str().unwrap(),
    ]);
    assert_fails(&o, 2, "frame_0001.png");
    assert_eq!(files_in(dir.path()), ["frame_0001.png", "frame_0002.png"]);
}

#[test]
fn bad_sizes_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let out = out.to_str().unwrap();
    assert_fails(&marcher(&["render", "--width", "0", "-o", out]), 2, "empty");
    assert_fails(
        &marcher(&["render", "--height", "0", "-o", out]),
        2,
        "empty",
    );
    // Beyond maxImageDimension2D, checked before anything is allocated.
    assert_fails(
        &marcher(&["render", "--width", "100000", "--height", "8", "-o", out]),
        2,
        "beyond this device's limit",
    );
    // Within it, but with per-pixel buffers beyond lavapipe's largest
    // storage buffer (128 MiB; 16 bytes a pixel, so 8.4 million pixels):
    // said before anything is bound.
    assert_fails(
        &marcher(&["render", "--width", "3000", "--height", "3000", "-o", out]),
        2,
        "beyond the largest storage buffer",
    );
    assert_fails(
        &marcher(&["render", "--fps", "0", "--frames", "2", "-o", out]),
        2,
        "--fps",
    );
    assert_fails(
        &marcher(&["render", "--frames", "0", "-o", out]),
        2,
        "--frames",
    );
    assert!(files_in(dir.path()).is_empty());
}

#[test]
fn bad_workgroups_name_the_limit() {
    let o = marcher(&[
        "render",
        "--workgroup",
        "64x64",
        "-o",
        "/tmp/never-written-marcher.png",
    ]);
    assert_fails(&o, 2, "maxComputeWorkGroupInvocations");
    let o = marcher(&[
        "render",
        "--workgroup",
        "16",
        "-o",
        "/tmp/never-written-marcher.png",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("WIDTHxHEIGHT"), "{}", stderr(&o));
    assert!(!Path::new("/tmp/never-written-marcher.png").exists());
}

#[test]
fn a_missing_output_folder_is_named() {
    let o = marcher(&["render", "-o", "/nonexistent/marcher/seed.png"]);
    assert_fails(&o, 2, "/nonexistent/marcher");
}

/// A file name with a newline or an escape sequence in it, or thousands of
/// characters long, is said escaped and cut: one line, no terminal control.
#[test]
fn untrusted_names_in_errors_stay_one_short_line() {
    for name in [
        "e\u{1b}[31mX\n.ron".to_string(),
        format!("{}.ron", "y".repeat(3000)),
    ] {
        let o = marcher(&["render", &name, "-o", "/tmp/never.png"]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err:?}");
        assert!(!err.trim_end().chars().any(char::is_control), "{err:?}");
        assert!(err.len() < 300, "{} bytes", err.len());
    }
}

/// Output names that are folders, or inside a file, are found before
/// anything renders: exit 2, words that say which, and nothing written
/// anywhere (`-o out/` once wrote `./out_0000.png` beside the folder).
#[test]
fn folder_like_outputs_are_refused_before_rendering() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("out")).unwrap();
    std::fs::write(dir.path().join("afile"), b"kept").unwrap();
    for (args, needle) in [
        (
            &["--frames", "2", "-o", "out/"][..],
            "names a folder, not a file",
        ),
        (&["-o", "out/"][..], "names a folder, not a file"),
        (&["-o", "newdir/"][..], "names a folder, not a file"),
        (
            &["--frames", "2", "-o", "newdir/."][..],
            "names a folder, not a file",
        ),
        (&["-o", "out"][..], "is a folder"),
        (
            &["-o", "afile/x.png"][..],
            "`afile`, which is a file, not a folder",
        ),
        (
            &["--frames", "2", "-o", "afile/x.png"][..],
            "which is a file, not a folder",
        ),
        (
            &["-o", "missing/x.png"][..],
            "the output folder `missing` does not exist",
        ),
    ] {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_marcher"))
            .arg("render")
            .args(["--width", "8", "--height", "8"])
            .args(args)
            .current_dir(dir.path())
            .output()
            .unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(needle),
            "{args:?}: expected `{needle}` in {err}"
        );
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        let mut all = files_in(dir.path());
        all.extend(files_in(&dir.path().join("out")));
        assert_eq!(all, ["afile", "out"], "{args:?}");
    }
}

#[test]
fn an_unknown_device_lists_the_real_ones() {
    // `devices` too: a device named that does not exist is an error.
    let o = marcher(&["--device", "7", "devices"]);
    assert_fails(&o, 2, "there is no device 7");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let o = marcher(&["--device", "7", "render", "-o", out.to_str().unwrap()]);
    assert_fails(&o, 2, "there is no device 7");
    assert!(stderr(&o).contains("llvmpipe"));
    let o = marcher(&[
        "render",
        "--device",
        "no-such-gpu",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_fails(&o, 2, "no device's name contains `no-such-gpu`");
    // By name, case-insensitively.
    let o = marcher(&[
        "render",
        "--device",
        "LLVMPIPE",
        "--width",
        "8",
        "--height",
        "8",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn no_vulkan_loader_says_what_to_install() {
    let o = marcher_env(
        &["devices"],
        &[("MARCHER_VULKAN_LOADER", "/nonexistent/libvulkan.so.1")],
    );
    assert_fails(&o, 1, "libvulkan1");
}

#[test]
fn no_vulkan_device_says_what_to_install() {
    // A loader that finds no driver at all.
    let o = marcher_env(
        &["devices"],
        &[
            ("VK_ICD_FILENAMES", "/nonexistent/icd.json"),
            ("VK_DRIVER_FILES", "/nonexistent/icd.json"),
        ],
    );
    assert_fails(&o, 1, "mesa-vulkan-drivers");
}

/// A frame that does not finish in time (a hang, as far as marcher can
/// tell) is one clear line and exit code 1, promptly, with nothing written:
/// the device is given up, not waited for. A 1600x1600 seed frame takes
/// lavapipe about half a second, five times the 0.1 s allowed here.
#[test]
fn a_frame_past_the_timeout_is_given_up_promptly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let start = std::time::Instant::now();
    let o = marcher_env(
        &[
            "render",
            "--width",
            "1600",
            "--height",
            "1600",
            "-o",
            out.to_str().unwrap(),
        ],
        &[
            ("MARCHER_FRAME_TIMEOUT", "0.1"),
            ("MARCHER_VALIDATION", "0"),
        ],
    );
    assert_fails(&o, 1, "did not finish a frame within 0.1 s");
    assert!(
        start.elapsed() < std::time::Duration::from_secs(30),
        "took {:?} to give up",
        start.elapsed()
    );
    assert!(files_in(dir.path()).is_empty());
    assert_fails(
        &marcher_env(&["devices"], &[("MARCHER_FRAME_TIMEOUT", "soon")]),
        2,
        "MARCHER_FRAME_TIMEOUT=soon",
    );
    // The switches take 1/0, on/off, true/false; anything else is said,
    // not taken as the default.
    for name in ["MARCHER_VALIDATION", "MARCHER_SORT_TILES"] {
        for bad in ["yes", "2", "tru", "1;rm"] {
            let o = marcher_env(&["devices"], &[(name, bad)]);
            assert_fails(&o, 2, &format!("{name}={bad}: give 1 or 0"));
        }
        for good in ["1", "0", "ON", " off ", "True", ""] {
            let o = marcher_env(&["devices"], &[(name, good)]);
            assert!(o.status.success(), "{name}={good:?}: {o:?}");
        }
    }
}

/// A compile that takes longer than `MARCHER_COMPILE_TIMEOUT` is given up
/// with one line, exit 1, promptly and with nothing written: 600 distinct
/// spheres take lavapipe's compiler seconds, past the 0.2 s allowed here.
/// A value marcher cannot take is refused before any work.
#[test]
fn a_compile_past_the_timeout_is_given_up_promptly() {
    let dir = tempfile::tempdir().unwrap();
    let kids: Vec<String> = (0..600)
        .map(|i| {
            let r = 0.1 + 0.0005 * f64::from(i);
            format!(
                "Translate(by: ({}, {}, 0), of: Sphere(radius: {r}))",
                i % 30,
                i / 30
            )
        })
        .collect();
    let scene = dir.path().join("many.ron");
    std::fs::write(&scene, format!("Scene(root: Union([{}]))", kids.join(", "))).unwrap();
    let out = dir.path().join("x.png");
    let start = std::time::Instant::now();
    let o = marcher_env(
        &[
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--width",
            "32",
            "--height",
            "18",
        ],
        &[("MARCHER_COMPILE_TIMEOUT", "0.2")],
    );
    assert_fails(&o, 1, "took more than 0.2 s (MARCHER_COMPILE_TIMEOUT sets");
    assert!(
        start.elapsed() < std::time::Duration::from_secs(20),
        "took {:?} to give up",
        start.elapsed()
    );
    assert!(!out.exists());
    assert_fails(
        &marcher_env(&["devices"], &[("MARCHER_COMPILE_TIMEOUT", "-3")]),
        2,
        "MARCHER_COMPILE_TIMEOUT=-3: give the seconds",
    );
}

/// The never-overwrite rule holds at the moment of writing, not only at
/// the early check: a frame's file that appears while the sequence is
/// rendering (after the check of every name) is kept, the run stops on it
/// with one line and exit 2, and no temporary file is left.
#[test]
fn a_file_made_during_a_sequence_is_not_clobbered() {
    let dir = tempfile::tempdir().unwrap();
    let base = dir.path().join("f.png");
    let frames = 300;
    let child = Command::new(env!("CARGO_BIN_EXE_marcher"))
        .args([
            "render",
            "--width",
            "64",
            "--height",
            "36",
            "--frames",
            &frames.to_string(),
            "-o",
            base.to_str().unwrap(),
        ])
        .env("RUST_LOG", "warn")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let last = dir.path().join(format!("f_{:04}.png", frames - 1));
    common::wait_for(&dir.path().join("f_0000.png"));
    std::fs::write(&last, b"precious").unwrap();
    let o = child.wait_with_output().unwrap();
    assert_fails(&o, 2, &format!("f_{:04}.png", frames - 1));
    assert!(stderr(&o).contains("--force"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&last).unwrap(), b"precious");
    let names = files_in(dir.path());
    assert!(
        names
            .iter()
            .all(|n| n.starts_with("f_") && n.ends_with(".png")),
        "left behind: {names:?}"
    );
    // Every frame before it was written whole.
    assert_eq!(names.len(), frames, "{names:?}");
    for n in &names[..frames - 1] {
        assert!(image::open(dir.path().join(n)).is_ok(), "{n}");
    }
}

/// Absurd numbers get one line and exit 2 before any work: a frame rate
/// whose sequence runs past any representable time, timing runs beyond a
/// measurement, sweep values a scene file would refuse (or a fractional
/// count), an unknown device for `devices`, and a negative size (named by
/// the argument parser as the value it is, not as an unknown argument).
#[test]
fn absurd_numbers_are_refused_in_one_line() {
    let thousands = format!(
        "steps={}",
        (1..=3000)
            .map(|i| i.to_string())
            .collect::<Vec<_>>()
            .join(",")
    );
    let cases: [(&[&str], &str); 14] = [
        (
            &[
                "render",
                "--time",
                "16777216",
                "--frames",
                "3",
                "-o",
                "/tmp/x.png",
            ],
            "are the same instant in float32",
        ),
        (
            &[
                "sweep", "--knobs", "steps", "--frames", "100", "--values", &thousands,
            ],
            "at most 100000 in all",
        ),
        (
            &[
                "render",
                "--time",
                "3.4028234e38",
                "--fps",
                "0.01",
                "--frames",
                "3",
            ],
            "beyond what a scene's time can be",
        ),
        (
            &["render", "--fps", "1e-300", "--frames", "3"],
            "--fps 1e-300 must be from 0.01 to 1000",
        ),
        (
            &["render", "--fps", "1e9", "--frames", "3"],
            "must be from 0.01 to 1000",
        ),
        (
            &["join", "--fps", "1e-300", "-o", "/tmp/x.gif", "/tmp/x.png"],
            "--fps 1e-300 must be from 0.01 to 1000",
        ),
        (
            &[
                "render",
                "--frames",
                "4",
                "--shard",
                "5/8",
                "-o",
                "/tmp/x.png",
            ],
            "--shard 5/8 takes no frame of a sequence of 4",
        ),
        (&["profile", "--frames", "4294967295"], "at most 100000"),
        (&["profile", "--warmup", "4294967295"], "at most 100000"),
        (&["sweep", "--values", "steps=0.4"], "steps is a count"),
        (
            &["sweep", "--values", "steps=1e30"],
            "march.max_steps must be from 1",
        ),
        (
            &["sweep", "--values", "epsilon=1e39"],
            "march.hit_epsilon must be a positive",
        ),
        (
            &["--device", "nosuch", "devices"],
            "no device's name contains `nosuch`",
        ),
        (
            &["render", "--width", "-3"],
            "invalid value '-3' for '--width",
        ),
    ];
    for (args, want) in cases {
        let o = marcher(args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: expected `{want}` in {err}");
        assert!(!err.contains("panicked"), "{err}");
        // clap adds a "For more information" line to its own errors.
        assert!(err.trim().lines().count() <= 3, "{err}");
    }
}

/// A sequence of 8 million frames (about the most whose instants float32
/// keeps apart: 4294967295 is refused for that) starts at once and holds
/// no memory per frame (the old code allocated 32 bytes a frame up front,
/// 137 GB for 4294967295, and aborted; 256 MB here).
#[test]
fn a_huge_sequence_allocates_nothing_per_frame() {
    let dir = tempfile::tempdir().unwrap();
    let base = dir.path().join("h.png");
    let child = Command::new(env!("CARGO_BIN_EXE_marcher"))
        .args([
            "render", "--width", "16", "--height", "16", "--frames", "8000000", "-o",
        ])
        .arg(&base)
        .env("MARCHER_VALIDATION", "0")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    common::wait_for(&dir.path().join("h_0000.png"));
    let status = std::fs::read_to_string(format!("/proc/{}/status", child.id())).unwrap();
    let rss_kib: u64 = status
        .lines()
        .find(|l| l.starts_with("VmRSS"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|n| n.parse().ok())
        .unwrap();
    common::signal(child.id(), "-INT");
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    // A 16x16 render holds about 140 MB (the driver, the compiler).
    assert!(rss_kib < 250 * 1024, "resident {rss_kib} KiB");
}

/// Standard output that cannot be written (a full disk, a closed pipe) is
/// one line and exit 1, not a panic.
#[test]
fn an_unwritable_standard_output_is_one_line() {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_marcher"))
        .args(["check", "--width", "16", "--height", "9"])
        .stdout(full)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("could not write to standard output"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}
