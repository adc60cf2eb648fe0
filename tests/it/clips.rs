//! Clips, posters and farms end to end, through the binary: GIFs and
//! videos, loops, sequences that resume, shards that add up to the whole,
//! posters in tiles equal to the whole image pixel for pixel, the
//! compositing passes, and the bad input of each.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::{files_in, marcher, marcher_env};

fn ok(o: &Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// One line naming `needle`, exit 2, no panic.
fn refused(o: &Output, needle: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains(needle), "expected `{needle}` in: {err}");
    assert_eq!(err.trim().lines().count(), 1, "more than one line: {err}");
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn pixels(path: &Path) -> image::RgbaImage {
    image::open(path).unwrap().to_rgba8()
}

fn scene(name: &str) -> String {
    format!("{}/scenes/{name}.ron", env!("CARGO_MANIFEST_DIR"))
}

/// The frames of a GIF, as RGBA, with their delays in hundredths.
fn gif_frames(path: &Path) -> Vec<(Vec<u8>, u16)> {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options
        .read_info(std::fs::File::open(path).unwrap())
        .unwrap();
    let mut frames = Vec::new();
    while let Some(f) = decoder.read_next_frame().unwrap() {
        frames.push((f.buffer.to_vec(), f.delay));
    }
    frames
}

/// The blend scene (4x anti-aliasing, textures, soft shadows, occlusion),
/// whole and in 23-pixel tiles (which do not divide the image, so the last
/// row and column of tiles hang over its edges): the same pixels, and the
/// same compositing passes.
#[test]
fn a_tiled_poster_equals_the_whole_image() {
    let dir = tempfile::tempdir().unwrap();
    let (whole, tiled) = (dir.path().join("whole.png"), dir.path().join("tiled.png"));
    let args = |out: &Path| {
        vec![
            "render".to_string(),
            scene("blend"),
            "--width".into(),
            "101".into(),
            "--height".into(),
            "57".into(),
            "--aov".into(),
            "depth,albedo".into(),
            "-o".into(),
            s(out).into(),
        ]
    };
    let run = |extra: &[&str], out: &Path| {
        let mut a = args(out);
        a.extend(extra.iter().map(|x| x.to_string()));
        ok(&marcher(&a.iter().map(String::as_str).collect::<Vec<_>>()))
    };
    run(&[], &whole);
    let said = run(&["--tile", "23"], &tiled);
    assert!(said.contains("15 tiles of 23x23"), "{said}");
    let (a, b) = (pixels(&whole), pixels(&tiled));
    assert_eq!(a.dimensions(), b.dimensions());
    let lit = a.pixels().filter(|p| p.0[..3] != [0, 0, 0]).count();
    assert!(lit > 101 * 57 / 2, "mostly black: {lit} lit pixels");
    let differ = a.pixels().zip(b.pixels()).filter(|(x, y)| x != y).count();
    assert_eq!(differ, 0, "{differ} pixels differ between whole and tiled");
    for pass in ["depth", "albedo"] {
        let read = |png: &Path| {
            let path = png.with_file_name(format!(
                "{}.{pass}.exr",
                png.file_stem().unwrap().to_str().unwrap()
            ));
            let image = exr::prelude::read_first_flat_layer_from_file(path).unwrap();
            image
                .layer_data
                .channel_data
                .list
                .iter()
                .flat_map(|c| c.sample_data.values_as_f32().collect::<Vec<_>>())
                .collect::<Vec<f32>>()
        };
        let (x, y) = (read(&whole), read(&tiled));
        assert_eq!(x.len(), y.len());
        let same = x
            .iter()
            .zip(&y)
            .all(|(p, q)| p == q || (p.is_nan() && q.is_nan()));
        assert!(same, "the {pass} pass differs between whole and tiled");
    }
    assert_eq!(
        files_in(dir.path()),
        [
            "tiled.albedo.exr",
            "tiled.depth.exr",
            "tiled.png",
            "whole.albedo.exr",
            "whole.depth.exr",
            "whole.png"
        ]
    );
}

/// A poster taller than the device's image limit (lavapipe: 16384 a side)
/// streams out row by row: the PNG has the full size.
#[test]
fn a_poster_taller_than_the_device_allows_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("tall.png");
    let whole = marcher(&["render", "--width", "8", "--height", "17000", "-o", s(&out)]);
    refused(&whole, "--tile");
    ok(&marcher_env(
        &[
            "render",
            "--width",
            "8",
            "--height",
            "17000",
            "--tile",
            "4096",
            "-o",
            s(&out),
        ],
        &[("MARCHER_VALIDATION", "0")],
    ));
    let (w, h) = image::image_dimensions(&out).unwrap();
    assert_eq!((w, h), (8, 17000));
}

/// A sphere of radius 1 at the origin seen from z = 5: the centre pixel's
/// depth is 4, its normal +z, its albedo the material's; a corner misses.
#[test]
fn the_compositing_passes_hold_depth_normal_and_albedo() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("ball.ron");
    std::fs::write(
        &file,
        r#"Scene(
            camera: LookAt(eye: (0, 0, 5), target: (0, 0, 0), fov: 40),
            materials: { "paint": (color: (0.8, 0.4, 0.2)) },
            root: Material(name: "paint", of: Sphere(radius: 1)),
        )"#,
    )
    .unwrap();
    let out = dir.path().join("ball.png");
    let said = ok(&marcher(&[
        "render",
        s(&file),
        "--width",
        "33",
        "--height",
        "33",
        "--aov",
        "depth,normal,albedo",
        "-o",
        s(&out),
    ]));
    // The `wrote` line names every file the frame is.
    for pass in ["depth", "normal", "albedo"] {
        assert!(said.contains(&format!("ball.{pass}.exr")), "{said}");
    }
    let read = |pass: &str| {
        let image = exr::prelude::read_first_flat_layer_from_file(
            dir.path().join(format!("ball.{pass}.exr")),
        )
        .unwrap();
        let mut chans: Vec<(String, Vec<f32>)> = image
            .layer_data
            .channel_data
            .list
            .iter()
            .map(|c| (c.name.to_string(), c.sample_data.values_as_f32().collect()))
            .collect();
        chans.sort_by(|a, b| a.0.cmp(&b.0));
        chans
    };
    let centre = 16 * 33 + 16;
    let depth = read("depth");
    assert_eq!(depth[0].0, "Z");
    assert!(
        (depth[0].1[centre] - 4.0).abs() < 1e-3,
        "{}",
        depth[0].1[centre]
    );
    assert!(depth[0].1[0].is_infinite(), "a miss is infinitely far");
    // Off the centre the depth is along the view, not along the ray; there
    // the two differ by a percent (the centre alone cannot tell them).
    let (x, y) = (22usize, 16usize);
    let tan = 20f64.to_radians().tan();
    let u = (2.0 * (x as f64 + 0.5) - 33.0) / 33.0;
    let v = -(2.0 * (y as f64 + 0.5) - 33.0) / 33.0;
    let len = (tan * tan * (u * u + v * v) + 1.0).sqrt();
    let dz = -1.0 / len;
    // The ray from (0, 0, 5) meets the unit ball at t.
    let b = 5.0 * dz;
    let t = -b - (b * b - 24.0).sqrt();
    let along_view = t * -dz;
    let got = f64::from(depth[0].1[y * 33 + x]);
    assert!(
        (got - along_view).abs() < 2e-3,
        "{got} against {along_view}"
    );
    assert!(t - along_view > 0.02, "the pixel cannot tell the two apart");
    let normal = read("normal");
    let n: Vec<f32> = ["B", "G", "R"]
        .iter()
        .map(|c| normal.iter().find(|(k, _)| k == c).unwrap().1[centre])
        .collect();
    // B, G, R = z, y, x.
    assert!(
        (n[0] - 1.0).abs() < 1e-3 && n[1].abs() < 1e-2 && n[2].abs() < 1e-2,
        "{n:?}"
    );
    let albedo = read("albedo");
    let get = |c: &str, i: usize| albedo.iter().find(|(k, _)| k == c).unwrap().1[i];
    assert!((get("R", centre) - 0.8).abs() < 1e-6 && (get("G", centre) - 0.4).abs() < 1e-6);
    assert_eq!((get("A", centre), get("A", 0)), (1.0, 0.0));
}

/// A frame is its PNG and its compositing passes, all or none: a later
/// frame's pass already there stops the run before its first frame (once
/// it wrote part of frame 1, then stopped); `--aov depth,depth` is one
/// pass; `--resume` renders again, whole, a frame made without its pass
/// and one whose pass is there but not its PNG (once counted done).
#[test]
fn a_frame_is_its_png_and_its_passes() {
    let dir = tempfile::tempdir().unwrap();
    let base = dir.path().join("s.png");
    let run = |aov: &str, extra: &[&str]| {
        let mut a = vec![
            "render", "--width", "24", "--height", "16", "--frames", "3", "-o",
        ];
        a.push(s(&base));
        if !aov.is_empty() {
            a.extend(["--aov", aov]);
        }
        a.extend_from_slice(extra);
        marcher(&a)
    };
    let pass = |i: u32| dir.path().join(format!("s_{i:04}.depth.exr"));
    let png = |i: u32| dir.path().join(format!("s_{i:04}.png"));
    std::fs::write(pass(1), b"someone's").unwrap();
    refused(&run("depth", &[]), "s_0001.depth.exr` exists");
    assert_eq!(files_in(dir.path()), ["s_0001.depth.exr"]);
    std::fs::remove_file(pass(1)).unwrap();

    ok(&run("depth,depth", &[]));
    let all = [
        "s_0000.depth.exr",
        "s_0000.png",
        "s_0001.depth.exr",
        "s_0001.png",
        "s_0002.depth.exr",
        "s_0002.png",
    ];
    assert_eq!(files_in(dir.path()), all);
    let before: Vec<Vec<u8>> = (0..3)
        .flat_map(|i| {
            [
                std::fs::read(png(i)).unwrap(),
                std::fs::read(pass(i)).unwrap(),
            ]
        })
        .collect();

    // Frames made without their passes are rendered again with them.
    for i in 0..3 {
        std::fs::remove_file(pass(i)).unwrap();
    }
    let said = ok(&run("depth", &["--resume"]));
    assert_eq!(
        said.lines().filter(|l| l.starts_with("wrote")).count(),
        3,
        "{said}"
    );
    assert_eq!(files_in(dir.path()), all);
    // Half frames: a pass without its PNG, a PNG without its pass.
    std::fs::remove_file(png(1)).unwrap();
    std::fs::remove_file(pass(2)).unwrap();
    let said = ok(&run("depth", &["--resume"]));
    assert_eq!(
        said.lines().filter(|l| l.starts_with("wrote")).count(),
        2,
        "{said}"
    );
    assert_eq!(files_in(dir.path()), all);
    let after: Vec<Vec<u8>> = (0..3)
        .flat_map(|i| {
            [
                std::fs::read(png(i)).unwrap(),
                std::fs::read(pass(i)).unwrap(),
            ]
        })
        .collect();
    assert!(
        before == after,
        "a frame rendered again is not the same frame"
    );
}

/// Shards 0/3, 1/3 and 2/3 write exactly the frames of the whole sequence
/// between them, byte for byte; joined, they make the clip rendered whole.
#[test]
fn shards_add_up_to_the_whole_sequence_and_join_into_its_clip() {
    let dir = tempfile::tempdir().unwrap();
    let (whole, shards) = (dir.path().join("whole"), dir.path().join("shards"));
    std::fs::create_dir_all(&whole).unwrap();
    std::fs::create_dir_all(&shards).unwrap();
    let base = ["render", "--width", "40", "--height", "24", "--frames", "7"];
    let run = |extra: &[&str]| {
        let mut a: Vec<&str> = base.to_vec();
        a.extend_from_slice(extra);
        ok(&marcher(&a))
    };
    run(&["-o", s(&whole.join("f.png"))]);
    let mut lines = 0;
    for i in 0..3 {
        let shard = format!("{i}/3");
        let said = run(&["--shard", &shard, "-o", s(&shards.join("f.png"))]);
        lines += said.lines().filter(|l| l.starts_with("wrote")).count();
    }
    assert_eq!(lines, 7, "each frame rendered by exactly one shard");
    let names = files_in(&whole);
    assert_eq!(names.len(), 7);
    assert_eq!(names, files_in(&shards));
    for n in &names {
        assert_eq!(
            std::fs::read(whole.join(n)).unwrap(),
            std::fs::read(shards.join(n)).unwrap(),
            "{n}"
        );
    }
    // The clip joined from the shards' frames is the one rendered directly.
    let direct = dir.path().join("direct.gif");
    run(&["-o", s(&direct)]);
    let joined = dir.path().join("joined.gif");
    let mut join = vec!["join", "--fps", "30", "-o", s(&joined)];
    let paths: Vec<PathBuf> = names.iter().map(|n| shards.join(n)).collect();
    join.extend(paths.iter().map(|p| s(p)));
    ok(&marcher(&join));
    assert_eq!(
        std::fs::read(&direct).unwrap(),
        std::fs::read(&joined).unwrap()
    );
}

/// An interrupted sequence resumes: the frames there are kept (not
/// rendered again), the missing ones are rendered, and the result equals
/// the uninterrupted one. A frame of another size stops --resume.
#[test]
fn a_sequence_resumes_where_it_stopped() {
    let dir = tempfile::tempdir().unwrap();
    let base = dir.path().join("r.png");
    let args = [
        "render",
        "--width",
        "32",
        "--height",
        "18",
        "--frames",
        "5",
        "-o",
        s(&base),
    ];
    ok(&marcher(&args));
    let frame = |i: u32| dir.path().join(format!("r_{i:04}.png"));
    let before: Vec<Vec<u8>> = (0..5).map(|i| std::fs::read(frame(i)).unwrap()).collect();
    std::fs::remove_file(frame(1)).unwrap();
    std::fs::remove_file(frame(4)).unwrap();
    // Without --resume the frames there are refused.
    refused(&marcher(&args), "--force");
    let mut resume = args.to_vec();
    resume.push("--resume");
    let o = marcher(&resume);
    let said = ok(&o);
    assert_eq!(
        said.lines().filter(|l| l.starts_with("wrote")).count(),
        2,
        "{said}"
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("3 of the 5 frames are there already"));
    for (i, b) in before.iter().enumerate() {
        assert_eq!(&std::fs::read(frame(i as u32)).unwrap(), b, "frame {i}");
    }
    // All there: nothing to do.
    let said = ok(&marcher(&resume));
    assert_eq!(said.lines().filter(|l| l.starts_with("wrote")).count(), 0);
    // A frame of another size is not this sequence's: another width,
    // another height, or both.
    for (w, h) in [(4, 4), (32, 17), (31, 18)] {
        image::RgbaImage::new(w, h).save(frame(2)).unwrap();
        let o = marcher(&resume);
        refused(&o, "--resume");
        assert!(
            String::from_utf8_lossy(&o.stderr).contains(&format!("is {w}x{h}, not 32x18")),
            "{w}x{h}"
        );
    }
    // Nor is a file that is not a whole PNG.
    std::fs::write(frame(2), b"\x89PNG half").unwrap();
    refused(&marcher(&resume), "--resume");
    // A header that claims 20000x20000 is refused from the header, without
    // decoding (once 518 MB for a 389 KB file).
    huge_png_header(&frame(2));
    let o = marcher(&resume);
    refused(&o, "is 20000x20000, not 32x18");
}

/// A PNG whose header claims 20000x20000 RGBA and whose data stops short.
fn huge_png_header(path: &Path) {
    let file = std::fs::File::create(path).unwrap();
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), 20000, 20000);
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().unwrap();
    writer
        .write_chunk(png::chunk::IDAT, &[0x78, 0x9c, 0x03, 0x00])
        .unwrap();
    writer.finish().unwrap();
}

/// `join` reads each frame's size from its header before decoding it: a
/// frame that claims 20000x20000 (once 2 GB and over a minute) is refused,
/// and so is a later frame of another size, each in one line, exit 2.
#[test]
fn join_checks_a_frames_size_before_decoding_it() {
    let dir = tempfile::tempdir().unwrap();
    let huge = dir.path().join("huge.png");
    huge_png_header(&huge);
    let small = dir.path().join("small.png");
    image::RgbaImage::new(8, 8).save(&small).unwrap();
    let other = dir.path().join("other.png");
    image::RgbaImage::new(8, 9).save(&other).unwrap();
    let out = dir.path().join("c.gif");
    let o = marcher(&["join", "-o", s(&out), s(&huge)]);
    refused(
        &o,
        "is 20000x20000; a clip's frames are at most 16384 a side",
    );
    let o = marcher(&["join", "-o", s(&out), s(&small), s(&other)]);
    refused(&o, "is 8x9, but the first frame is 8x8");
    assert!(!out.exists());
}

/// A GIF of three frames: three frames of the right size, each close to
/// the PNG of the same time (a palette of 256 colours, dithered), with
/// delays that keep 30 fps on average.
#[test]
fn a_gif_holds_the_frames_of_the_sequence() {
    let dir = tempfile::tempdir().unwrap();
    let gif = dir.path().join("c.gif");
    let pngs = dir.path().join("c.png");
    let args = [
        "render",
        scene("blend").leak(),
        "--width",
        "64",
        "--height",
        "36",
        "--frames",
        "3",
    ];
    let mut a = args.to_vec();
    a.extend(["-o", s(&gif)]);
    let said = ok(&marcher(&a));
    assert!(said.contains("3 frames"), "{said}");
    let mut a = args.to_vec();
    a.extend(["-o", s(&pngs)]);
    ok(&marcher(&a));
    let frames = gif_frames(&gif);
    assert_eq!(frames.len(), 3);
    let delays: u32 = frames.iter().map(|f| u32::from(f.1)).sum();
    assert_eq!(delays, 10, "3 frames at 30 fps are 10 hundredths");
    for (i, (rgba, _)) in frames.iter().enumerate() {
        let png = pixels(&dir.path().join(format!("c_{i:04}.png")));
        assert_eq!(rgba.len(), png.as_raw().len());
        // Dithering trades each pixel's error for its neighbourhood's
        // mean: compare 4x4 blocks.
        let mean = block_error(rgba, png.as_raw(), 64, 36, 4);
        assert!(
            mean < 2.0,
            "frame {i}'s 4x4 blocks are {mean} levels off its PNG"
        );
    }
}

/// The mean over channels and `k` x `k` blocks of the blocks' mean
/// difference, in levels.
fn block_error(a: &[u8], b: &[u8], w: usize, h: usize, k: usize) -> f64 {
    let mut total = 0.0;
    let mut n = 0;
    for by in 0..h / k {
        for bx in 0..w / k {
            for c in 0..3 {
                let mut d = 0.0;
                for y in by * k..by * k + k {
                    for x in bx * k..bx * k + k {
                        let i = (y * w + x) * 4 + c;
                        d += f64::from(a[i]) - f64::from(b[i]);
                    }
                }
                total += (d / (k * k) as f64).abs();
                n += 1;
            }
        }
    }
    total / f64::from(n)
}

/// `--loop` renders one period of the seed (4 pi s): at 4 fps, 50 frames,
/// whose step brings the frame after the last back to the first.
#[test]
fn a_loop_is_one_period_of_the_scene() {
    let dir = tempfile::tempdir().unwrap();
    let gif = dir.path().join("orbit.gif");
    let said = ok(&marcher(&[
        "render",
        "--loop",
        "--fps",
        "4",
        "--width",
        "24",
        "--height",
        "14",
        "--time",
        "0",
        "-o",
        s(&gif),
    ]));
    assert!(said.contains("50 frames"), "{said}");
    assert_eq!(gif_frames(&gif).len(), 50);
    // The frame one period on is the first frame again.
    let period = 4.0 * std::f64::consts::PI;
    let first = dir.path().join("t0.png");
    let again = dir.path().join("tp.png");
    for (out, t) in [(&first, 0.0), (&again, period)] {
        ok(&marcher(&[
            "render",
            "--width",
            "24",
            "--height",
            "14",
            "--time",
            &format!("{t}"),
            "-o",
            s(out),
        ]));
    }
    let (a, b) = (pixels(&first), pixels(&again));
    assert!(common::pixels_differing(a.as_raw(), b.as_raw(), 8) <= 2);
    // A scene that stops has no period to loop.
    let still = dir.path().join("still.ron");
    std::fs::write(
        &still,
        "Scene(camera: LookAt(eye: (0, 0, 5), target: (0, 0, 0)), lights: [], root: Sphere(radius: 1))",
    )
    .unwrap();
    refused(
        &marcher(&[
            "render",
            s(&still),
            "--loop",
            "-o",
            s(&dir.path().join("x.gif")),
        ]),
        "--loop",
    );
}

/// MP4 and WebM go through ffmpeg: with a stand-in `ffmpeg` on the PATH
/// (a script that keeps its arguments and counts the bytes it is fed),
/// the frames arrive raw, whole, in the size and rate asked, and the clip
/// is moved into place; without one, the error says how to install it.
#[test]
fn videos_pipe_raw_frames_to_ffmpeg() {
    let dir = tempfile::tempdir().unwrap();
    let bin = dir.path().join("bin");
    std::fs::create_dir(&bin).unwrap();
    let fake = bin.join("ffmpeg");
    std::fs::write(
        &fake,
        format!(
            "#!/bin/sh\necho \"$@\" > {0}/args\nbytes=$(wc -c | tr -d ' ')\necho $bytes > {0}/bytes\n\
             for last; do :; done\necho video > \"$last\"\n",
            dir.path().display()
        ),
    )
    .unwrap();
    std::os::unix::fs::PermissionsExt::set_mode(
        &mut std::fs::metadata(&fake).unwrap().permissions(),
        0o755,
    );
    std::fs::set_permissions(&fake, std::os::unix::fs::PermissionsExt::from_mode(0o755)).unwrap();
    let out = dir.path().join("v.mp4");
    let path = format!("{}:/usr/bin:/bin", bin.display());
    ok(&marcher_env(
        &[
            "render",
            "--width",
            "30",
            "--height",
            "20",
            "--frames",
            "4",
            "--fps",
            "24",
            "-o",
            s(&out),
        ],
        &[("PATH", &path)],
    ));
    let args = std::fs::read_to_string(dir.path().join("args")).unwrap();
    assert!(
        args.contains("-f rawvideo -pix_fmt rgba -s 30x20 -framerate 24"),
        "{args}"
    );
    assert!(args.contains("-f mp4"), "{args}");
    let bytes: usize = std::fs::read_to_string(dir.path().join("bytes"))
        .unwrap()
        .trim()
        .parse()
        .unwrap();
    assert_eq!(bytes, 4 * 30 * 20 * 4);
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "video\n");
    // No ffmpeg at all.
    let o = marcher_env(
        &[
            "render",
            "--frames",
            "2",
            "-o",
            s(&dir.path().join("w.webm")),
        ],
        &[("PATH", "/nonexistent")],
    );
    refused(&o, "apt-get install ffmpeg");
    assert!(!dir.path().join("w.webm").exists());
}

/// ffmpeg as it misbehaves: one that says 200 KB on stderr before it reads
/// a frame (an unread pipe once blocked it and marcher for good), one that
/// dies on its first frames (its own reason is the error, not "Broken
/// pipe"), one that exits 0 having written nothing (once a 0-byte clip
/// and "wrote"). The first ends in a clip, the others in exit 1 with
/// ffmpeg's words and no file.
#[test]
fn a_misbehaving_ffmpeg_is_read_and_reported() {
    let dir = tempfile::tempdir().unwrap();
    let stand_in = |name: &str, script: &str| {
        let bin = dir.path().join(name);
        std::fs::create_dir(&bin).unwrap();
        let exe = bin.join("ffmpeg");
        std::fs::write(&exe, format!("#!/bin/sh\nfor last; do :; done\n{script}")).unwrap();
        std::fs::set_permissions(&exe, std::os::unix::fs::PermissionsExt::from_mode(0o755))
            .unwrap();
        format!("{}:/usr/bin:/bin", bin.display())
    };
    let chatty = stand_in(
        "chatty",
        "head -c 200000 /dev/zero | tr '\\0' x >&2\ncat > /dev/null\necho video > \"$last\"\n",
    );
    let dies = stand_in(
        "dies",
        "head -c 100 > /dev/null\necho \"Unknown encoder 'libx264'\" >&2\nexit 1\n",
    );
    let silent = stand_in("silent", "cat > /dev/null\nexit 0\n");
    let run = |path: &str, out: &Path| {
        let mut child = Command::new(env!("CARGO_BIN_EXE_marcher"))
            .args([
                "render", "--width", "64", "--height", "36", "--frames", "30", "-o",
            ])
            .arg(out)
            .env("PATH", path)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let start = std::time::Instant::now();
        while child.try_wait().unwrap().is_none() {
            if start.elapsed() > std::time::Duration::from_secs(120) {
                let _ = child.kill();
                panic!("marcher and ffmpeg are stuck on {}", out.display());
            }
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
        child.wait_with_output().unwrap()
    };
    let out = dir.path().join("chatty.mp4");
    let o = run(&chatty, &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "video\n");
    for (path, name, said) in [
        (&dies, "dies.mp4", "Unknown encoder 'libx264'"),
        (&silent, "silent.mp4", "wrote nothing"),
    ] {
        let out = dir.path().join(name);
        let o = run(path, &out);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{name}: {err}");
        assert!(err.contains(said), "{name}: {err}");
        assert!(!err.contains("Broken pipe"), "{name}: {err}");
        let errors = err.lines().filter(|l| !l.starts_with("marcher: warning:"));
        assert_eq!(errors.count(), 1, "{name}: {err}");
        assert!(!out.exists(), "{name}");
        let left: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().ends_with(".part"))
            .collect();
        assert!(left.is_empty(), "{name}: a temporary is left");
    }
}

/// Ctrl-C in a clip: no clip, no temporary file.
#[test]
fn an_interrupted_clip_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("long.gif");
    let mut child = Command::new(env!("CARGO_BIN_EXE_marcher"))
        .args([
            "render", "--width", "32", "--height", "18", "--frames", "100000", "-o",
        ])
        .arg(&out)
        .env("MARCHER_VALIDATION", "0")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait for the first frame to be in.
    let mut stdout = std::io::BufReader::new(child.stdout.take().unwrap());
    let mut line = String::new();
    std::io::BufRead::read_line(&mut stdout, &mut line).unwrap();
    assert!(line.starts_with("frame 0"), "{line}");
    common::signal(child.id(), "-INT");
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not written"));
    assert!(
        files_in(dir.path()).is_empty(),
        "{:?}",
        files_in(dir.path())
    );
}

#[test]
fn bad_clip_and_farm_flags_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let out = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let cases: &[(&[&str], &str)] = &[
        (&["-o", &out("a.avi")], "unknown extension `.avi`"),
        (
            &["--frames", "4", "--shard", "2/2", "-o", &out("a.png")],
            "below N",
        ),
        (
            &["--frames", "4", "--shard", "0/0", "-o", &out("a.png")],
            "at least 1",
        ),
        (
            &["--frames", "4", "--shard", "x", "-o", &out("a.png")],
            "--shard",
        ),
        (&["--shard", "0/2", "-o", &out("a.png")], "--shard"),
        (
            &["--frames", "4", "--shard", "0/2", "-o", &out("a.gif")],
            "marcher join",
        ),
        (&["--tile", "0", "-o", &out("a.png")], "--tile 0"),
        (&["--tile", "100000", "-o", &out("a.png")], "--tile 100000"),
        (&["-o", &out("a.gif")], "--frames, --seconds or --loop"),
        (&["--resume", "-o", &out("a.png")], "--resume"),
        (&["--seconds", "0", "-o", &out("a.gif")], "--seconds"),
        (
            &["--frames", "3", "--aov", "depth", "-o", &out("a.gif")],
            "--aov",
        ),
        (&["--frames", "2", "--loop", "-o", &out("a.gif")], "--loop"),
    ];
    for (args, needle) in cases {
        let mut a = vec!["render", "--width", "16", "--height", "16"];
        a.extend_from_slice(args);
        let o = marcher(&a);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(needle),
            "{args:?}: expected `{needle}` in {err}"
        );
    }
    assert!(files_in(dir.path()).is_empty());
    let o = marcher(&["join", "-o", &out("j.gif"), &out("missing.png")]);
    refused(&o, "missing.png");
    assert!(files_in(dir.path()).is_empty());
}
