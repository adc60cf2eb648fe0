//! The commands, run on a parsed and validated configuration.

use crate::render::FromScene;
use crate::render::Params;
use anyhow::{Context as _, Result};

use crate::cli::{BenchOpts, Command, GalleryConfig, Opts, ProfileOpts, SweepOpts};
use crate::error::bad_input;
use crate::render::{check_extent, check_workgroup, CompiledScene, Renderer};
use crate::scene::Scene;
use crate::vulkan::{adapters, choose, Device, DeviceSelector, Instance, InstanceDesc};
use crate::{output, vulkan};

pub fn run(opts: Opts) -> Result<()> {
    crate::vulkan::check_environment().map_err(bad_input)?;
    for folder in &opts.glsl_path {
        if !folder.is_dir() {
            return Err(bad_input(format!(
                "--glsl-path `{}`: no such folder",
                crate::scene::source::shown(&folder.display().to_string())
            )));
        }
    }
    crate::scene::set_glsl_folders(opts.glsl_path.clone());
    match opts.command {
        Command::Devices => devices(opts.device.as_ref()),
        Command::Render(render_opts) => render(render_opts, opts.device.as_ref()),
        Command::Join(join_opts) => join(&join_opts),
        Command::Gallery(gallery_opts) => {
            let config = gallery_opts.into_config()?;
            gallery(&config, opts.device.as_ref())
        }
        Command::View(v) => crate::view::run(v.into_config(opts.device)?),
        Command::Profile(p) => profile(&p, opts.device.as_ref()),
        Command::Sweep(s) => sweep(&s, opts.device.as_ref()),
        Command::Tune(t) => tune(&t, opts.device.as_ref()),
        Command::Bench(b) => bench(&b, opts.device.as_ref()),
        Command::Check(c) => check(&c, opts.device.as_ref()),
        Command::Diff(d) => diff(&d),
    }
}

fn check(opts: &crate::cli::CheckOpts, selector: Option<&DeviceSelector>) -> Result<()> {
    use crate::check::Verdict;
    let cfg = opts.config()?;
    let scene = load_scene(opts.scene.as_deref())?;
    let device = Device::open(selector)?;
    check_extent(&device, cfg.width, cfg.height).map_err(bad_input)?;
    let findings = crate::check::check(&device, &scene, &cfg)?;
    if opts.json {
        println!("{}", serde_json::to_string_pretty(&findings)?);
    } else {
        println!(
            "{} at {}x{}, t = {}:",
            scene.path.display(),
            cfg.width,
            cfg.height,
            cfg.time
        );
        for f in &findings {
            println!("{f}");
        }
    }
    let failed = findings
        .iter()
        .filter(|f| f.verdict == Verdict::Fail)
        .count();
    if failed > 0 {
        return Err(crate::check::Failed(failed).into());
    }
    Ok(())
}

fn devices(selector: Option<&DeviceSelector>) -> Result<()> {
    let instance = Instance::new(&InstanceDesc::default())?;
    let all = adapters(&instance)?;
    if all.is_empty() {
        return Err(vulkan::VkError::NoDevice.into());
    }
    // A device the user named must exist, here as for every command.
    let chosen = match choose(&all, selector) {
        Ok(a) => Some(a.index),
        Err(e) if selector.is_some() => return Err(bad_input(e)),
        Err(_) => None,
    };
    for a in &all {
        println!(
            "{}: {}  [{}, Vulkan {}, timestamps {}{}]{}",
            a.index,
            a.name,
            a.kind_name(),
            a.api_version_string(),
            if a.timestamps { "yes" } else { "no" },
            if a.timestamps {
                format!(", {} ns/tick", a.limits.timestamp_period)
            } else {
                String::new()
            },
            if chosen == Some(a.index) {
                "  (chosen)"
            } else {
                ""
            },
        );
    }
    Ok(())
}

/// The scene a command names, or the seed scene; a mistake in it is the
/// user's (exit 2).
fn load_scene(path: Option<&std::path::Path>) -> Result<Scene> {
    let scene = Scene::load_or_seed(path).map_err(|e| crate::error::BadInput(e.to_string()))?;
    for note in &scene.notes {
        eprintln!("marcher: warning: {note}");
    }
    Ok(scene)
}

fn render(opts: crate::cli::RenderOpts, selector: Option<&DeviceSelector>) -> Result<()> {
    // Everything the user wrote is checked before the device starts.
    let mut scene = load_scene(opts.scene.as_deref())?;
    let config = opts.into_config(&scene)?;
    scene.file.debug = config.debug;
    scene.file.aov = !config.aov.is_empty();
    let device = Device::open(selector)?;
    let extent = match config.tile {
        Some(t) => {
            let [w, h] = crate::job::tile_extent(&config, t);
            let max = device.adapter.limits.max_image_dimension2_d;
            if t > max {
                return Err(bad_input(format!(
                    "--tile {t} is beyond {}'s limit of {max} pixels a side",
                    device.adapter.name
                )));
            }
            check_extent(&device, w, h).map_err(|e| bad_input(format!("--tile {t}: {e}")))?;
            [w, h]
        }
        None => {
            check_extent(&device, config.width, config.height)
                .map_err(|e| bad_input(format!("{e}; --tile renders it in parts")))?;
            [config.width, config.height]
        }
    };
    check_workgroup(&device, config.workgroup).map_err(bad_input)?;
    let compiled = CompiledScene::new(&scene)?;
    let mut renderer = Renderer::new(&device, &compiled, extent, config.workgroup)?;
    output::remove_stale_temporaries(output::folder_of(&config.output));
    // Ctrl-C stops between frames (and tiles): the frame at hand is written
    // whole, a clip or poster not finished is not written at all.
    crate::interrupt::install();
    if let Some(w) = crate::check::precision_warning(&scene, config.frame(0).0) {
        eprintln!("marcher: warning: {w}");
    }
    // (The job says what makes its frames less than trustworthy, also when
    // Ctrl-C stops it.)
    crate::job::run(&config, &scene, &mut renderer, &device.adapter.name).map(|_| ())
}

/// A picture's size from its header, before it is decoded, refused past
/// the limits on what marcher reads (`what` names the pictures in the
/// message).
fn size_within_limits(path: &std::path::Path, what: &str) -> Result<(u32, u32)> {
    use crate::interface::limits::{MAX_JOIN_PIXELS, MAX_JOIN_SIDE};
    let (w, h) = crate::output::image_size(path).map_err(bad_input)?;
    if w > MAX_JOIN_SIDE || h > MAX_JOIN_SIDE || u64::from(w) * u64::from(h) > MAX_JOIN_PIXELS {
        return Err(bad_input(format!(
            "`{}` is {w}x{h}; {what} at most {MAX_JOIN_SIDE} a side and {} million pixels",
            path.display(),
            MAX_JOIN_PIXELS / 1_000_000
        )));
    }
    Ok((w, h))
}

/// Compares two pictures; exit 1 (an error line) past the tolerance.
fn diff(opts: &crate::cli::DiffOpts) -> Result<()> {
    for (what, v) in [("--max-mean", opts.max_mean), ("--max-p99", opts.max_p99)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(bad_input(format!(
                "{what} {v}: give a number of levels, 0 or more"
            )));
        }
    }
    if let Some(h) = &opts.heatmap {
        crate::output::check_writable(h, opts.force)?;
    }
    let read = |path: &std::path::Path| -> Result<crate::render::Frame> {
        size_within_limits(path, "pictures compared are")?;
        let image = image::open(path)
            .map_err(|e| bad_input(format!("`{}`: {e}", path.display())))?
            .to_rgba8();
        let (width, height) = image.dimensions();
        Ok(crate::render::Frame {
            width,
            height,
            rgba: image.into_raw(),
            gpu_ms: None,
            passes: vec![],
            tally: Default::default(),
            evals: None,
            depth: None,
            aov: None,
        })
    };
    let (a, b) = (read(&opts.test)?, read(&opts.reference)?);
    if (a.width, a.height) != (b.width, b.height) {
        return Err(bad_input(format!(
            "`{}` is {}x{} and `{}` {}x{}: only pictures of one size compare",
            opts.test.display(),
            a.width,
            a.height,
            opts.reference.display(),
            b.width,
            b.height
        )));
    }
    // Per pixel, the mean over RGB of the difference in levels.
    let mut d: Vec<f64> = a
        .rgba
        .chunks(4)
        .zip(b.rgba.chunks(4))
        .map(|(p, q)| (0..3).map(|k| f64::from(p[k].abs_diff(q[k]))).sum::<f64>() / 3.0)
        .collect();
    let over2 = a
        .rgba
        .chunks(4)
        .zip(b.rgba.chunks(4))
        .filter(|(p, q)| p.iter().zip(q.iter()).any(|(x, y)| x.abs_diff(*y) > 2))
        .count();
    let mean = d.iter().sum::<f64>() / d.len().max(1) as f64;
    d.sort_by(f64::total_cmp);
    let p99 = d[((d.len() as f64 * 0.99) as usize).min(d.len() - 1)];
    let (map, flip) = crate::profile::metrics::flip_map(&a, &b);
    let pixels = d.len() as f64;
    let line = format!(
        "`{}` against `{}` ({}x{}): mean {mean:.3} levels, p99 {p99:.1}, {:.3}% of pixels more \
         than 2 levels off, FLIP {flip:.4}",
        opts.test.display(),
        opts.reference.display(),
        a.width,
        a.height,
        100.0 * over2 as f64 / pixels
    );
    println!("{line}");
    if let Some(h) = &opts.heatmap {
        let rgba = crate::profile::metrics::heatmap(&map, a.width, a.height);
        crate::output::write_png(h, a.width, a.height, &rgba, opts.force)?;
    }
    if mean > opts.max_mean || p99 > opts.max_p99 {
        anyhow::bail!(
            "the pictures differ past the tolerance (mean at most {}, p99 at most {})",
            opts.max_mean,
            opts.max_p99
        );
    }
    Ok(())
}

/// Joins PNG frames into a clip (its size the first frame's).
fn join(opts: &crate::cli::JoinOpts) -> Result<()> {
    let format = opts.check()?;
    crate::interrupt::install();
    let mut clip: Option<(crate::clip::Clip, (u32, u32))> = None;
    for path in &opts.frames {
        if crate::interrupt::requested() {
            return Err(crate::interrupt::Interrupted(format!(
                "`{}` was not written",
                opts.output.display()
            ))
            .into());
        }
        let (fw, fh) = size_within_limits(path, "a clip's frames are")?;
        if let Some((_, (w, h))) = &clip {
            if (fw, fh) != (*w, *h) {
                return Err(bad_input(format!(
                    "`{}` is {fw}x{fh}, but the first frame is {w}x{h}: a clip's frames have one \
                     size",
                    path.display()
                )));
            }
        }
        let frame = image::open(path)
            .map_err(|e| bad_input(format!("`{}`: {e}", path.display())))?
            .to_rgba8();
        let (c, (w, h)) = match &mut clip {
            Some(c) => c,
            None => {
                let (width, height) = frame.dimensions();
                let c = crate::clip::Clip::create(&crate::clip::Spec {
                    path: &opts.output,
                    format,
                    width,
                    height,
                    fps: opts.fps,
                    force: opts.force,
                })?;
                clip.insert((c, (width, height)))
            }
        };
        if frame.dimensions() != (*w, *h) {
            return Err(bad_input(format!(
                "`{}` is {}x{}, but the first frame is {w}x{h}: a clip's frames have one size",
                path.display(),
                frame.width(),
                frame.height()
            )));
        }
        c.push(frame.as_raw())?;
    }
    let (c, (w, h)) = clip.ok_or_else(|| bad_input("join needs at least one frame"))?;
    c.finish()?;
    println!(
        "wrote {} ({} frames, {w}x{h}, {} fps)",
        opts.output.display(),
        opts.frames.len(),
        opts.fps
    );
    Ok(())
}

fn gallery(config: &GalleryConfig, selector: Option<&DeviceSelector>) -> Result<()> {
    // Every scene is read and checked before the device starts.
    let scenes = config
        .jobs
        .iter()
        .map(|(path, _)| load_scene(Some(path)))
        .collect::<Result<Vec<_>>>()?;
    let device = Device::open(selector)?;
    check_extent(&device, config.width, config.height).map_err(bad_input)?;
    for (scene, (path, out)) in scenes.iter().zip(&config.jobs) {
        let mut renderer = Renderer::new(
            &device,
            &CompiledScene::new(scene)?,
            [config.width, config.height],
            crate::render::DEFAULT_WORKGROUP,
        )?;
        let frame = renderer
            .frame_at(&Params::shutter(scene, config.time, None))
            .with_context(|| format!("rendering {}", path.display()))?;
        let pixels = u64::from(frame.width) * u64::from(frame.height) * scene.tally_times();
        for w in frame.tally.warnings(pixels) {
            eprintln!("marcher: warning: {}: {w}", path.display());
        }
        output::write_png(out, frame.width, frame.height, &frame.rgba, config.force)?;
        println!(
            "wrote {} from {}{}",
            out.display(),
            path.display(),
            frame
                .gpu_ms
                .map(|ms| format!(" (GPU {ms:.1} ms)"))
                .unwrap_or_default()
        );
    }
    Ok(())
}

fn profile(opts: &ProfileOpts, selector: Option<&DeviceSelector>) -> Result<()> {
    opts.check()?;
    let whole = load_scene(opts.scene.as_deref())?;
    let mut scene = whole.clone();
    for effect in &opts.without {
        if !scene.has_effect(*effect) {
            let listed: Vec<&str> = scene.file.effects.iter().map(|e| e.kind().name()).collect();
            return Err(bad_input(format!(
                "--without {}: {} lists no such effect; it lists {}",
                effect.name(),
                scene.path.display(),
                if listed.is_empty() {
                    "none".to_string()
                } else {
                    listed.join(", ")
                }
            )));
        }
        scene = scene.without_effect(*effect);
    }
    let device = Device::open(selector)?;
    check_extent(&device, opts.at.width, opts.at.height).map_err(bad_input)?;
    for wg in &opts.workgroup {
        check_workgroup(&device, *wg).map_err(bad_input)?;
    }
    if !opts.without.is_empty() && opts.workgroup.len() == 1 && !opts.json {
        // What the effects cost: the scene as written beside it without
        // them, in interleaved rounds (lavapipe's times drift between runs).
        const ROUNDS: u32 = 3;
        let cfg = crate::profile::ProfileConfig {
            width: opts.at.width,
            height: opts.at.height,
            time: opts.at.time,
            frames: opts.frames.div_ceil(ROUNDS).max(1),
            warmup: opts.warmup,
            workgroup: opts.workgroup[0],
        };
        let mut rounds = Vec::new();
        for _ in 0..ROUNDS {
            let with = crate::profile::profile(&device, &whole, &cfg)?;
            let without = crate::profile::profile(&device, &scene, &cfg)?;
            rounds.push((with, without));
        }
        print!("{}", crate::profile::without_table(&rounds, &opts.without));
        return Ok(());
    }
    let mut profiles = Vec::new();
    for wg in &opts.workgroup {
        let cfg = crate::profile::ProfileConfig {
            width: opts.at.width,
            height: opts.at.height,
            time: opts.at.time,
            frames: opts.frames,
            warmup: opts.warmup,
            workgroup: *wg,
        };
        profiles.push(crate::profile::profile(&device, &scene, &cfg)?);
    }
    if opts.json {
        let value = if profiles.len() == 1 {
            serde_json::to_string_pretty(&profiles[0])?
        } else {
            serde_json::to_string_pretty(&profiles)?
        };
        println!("{value}");
        return Ok(());
    }
    if profiles.len() == 1 {
        print!("{}", crate::profile::table(&profiles[0]));
        return Ok(());
    }
    print!("{}", crate::profile::workgroup_table(&profiles));
    Ok(())
}

/// A device that can render `width` x `height` and write timestamps, for
/// `what` (a command that times frames).
fn timed_device(
    selector: Option<&DeviceSelector>,
    width: u32,
    height: u32,
    what: &str,
) -> Result<std::sync::Arc<Device>> {
    let device = Device::open(selector)?;
    check_extent(&device, width, height).map_err(bad_input)?;
    if !device.adapter.timestamps {
        anyhow::bail!(
            "{} cannot write timestamps, so {what} cannot time anything",
            device.adapter.name
        );
    }
    Ok(device)
}

/// The scenes `bench` runs when none is named: the seed and four of the
/// gallery's.
const BENCH_SCENES: [&str; 4] = [
    "scenes/blend.ron",
    "scenes/fractal.ron",
    "scenes/infinite.ron",
    "scenes/mirrors.ron",
];

fn bench(opts: &BenchOpts, selector: Option<&DeviceSelector>) -> Result<()> {
    use crate::profile::bench;
    let cfg = opts.config()?;
    let scenes = if opts.scenes.is_empty() {
        let mut v = vec![Scene::seed()];
        for p in BENCH_SCENES {
            v.push(load_scene(Some(std::path::Path::new(p))).map_err(|e| {
                bad_input(format!(
                    "{e} (with no scene named, bench runs the gallery's from the checkout)"
                ))
            })?);
        }
        v
    } else {
        opts.scenes
            .iter()
            .map(|p| load_scene(Some(p)))
            .collect::<Result<Vec<_>>>()?
    };
    let device = timed_device(selector, cfg.width, cfg.height, "a bench")?;
    let bar = indicatif::ProgressBar::new(scenes.len() as u64 * u64::from(cfg.rounds) * 2);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} {msg} [{elapsed}]")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let mut out = bench::Bench {
        device: device.adapter.name.clone(),
        width: cfg.width,
        height: cfg.height,
        frames: cfg.frames,
        rounds: cfg.rounds,
        scenes: Vec::new(),
    };
    for scene in &scenes {
        bar.set_message(scene.path.display().to_string());
        out.scenes
            .push(bench::bench_scene(&device, scene, &cfg, &|| bar.inc(1))?);
    }
    bar.finish_and_clear();
    if opts.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        print!("{}", bench::table(&out));
    }
    Ok(())
}

fn sweep(opts: &SweepOpts, selector: Option<&DeviceSelector>) -> Result<()> {
    use crate::profile::{plot, report, sweep};
    let scene = load_scene(opts.scene.as_deref())?;
    let knobs = opts.knobs(&scene)?;
    if opts.out.exists() && !opts.out.is_dir() {
        return Err(bad_input(format!(
            "`{}` is not a folder",
            opts.out.display()
        )));
    }
    let files = report::FILES.map(|f| opts.out.join(f));
    if opts.out.is_dir() {
        for f in &files {
            output::check_writable(f, opts.force)?;
        }
    }
    let device = timed_device(selector, opts.at.width, opts.at.height, "a sweep")?;
    std::fs::create_dir_all(&opts.out)
        .with_context(|| format!("making the folder `{}`", opts.out.display()))?;
    // Ctrl-C finishes the row at hand and keeps the rows done.
    crate::interrupt::install();

    let cfg = opts.config(knobs);
    let bar = indicatif::ProgressBar::new(sweep::row_count(&cfg) as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} {msg} [{elapsed}]")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let rows = sweep::row_count(&cfg);
    let mut measured = 0;
    let result = sweep::sweep(
        &device,
        &scene,
        &cfg,
        crate::interrupt::flag(),
        &mut |p| match p {
            sweep::Progress::Measured(row) => {
                measured += 1;
                bar.set_message(format!("error of {}={}", row.knob, row.value));
                bar.inc(1);
                // For logs, where the bar does not show (RUST_LOG=info).
                log::info!(
                    "sweep row {measured}/{rows}: {}={} (FLIP {:.4} against the all-knobs reference)",
                    row.knob,
                    row.value,
                    row.vs_all.flip
                );
                if measured == rows {
                    bar.set_position(0);
                    bar.set_length(u64::from(cfg.rounds));
                }
            }
            sweep::Progress::Round { round, settings } => {
                bar.set_message(format!("timing: round {round} ({settings} settings)"));
                if round > cfg.rounds {
                    bar.set_length(u64::from(round));
                }
                bar.set_position(u64::from(round));
                log::info!("sweep round {round}: {settings} settings timed");
            }
        },
    )?;
    bar.finish_and_clear();
    let stopped = crate::interrupt::requested();

    let points: Vec<plot::Point> = result.rows.iter().skip(2).map(report::point).collect();
    // The baseline is the 1 every time is relative to (its row's interval
    // is its second timing in each round against its first: the noise).
    let mut baseline = report::point(&result.rows[1]);
    if baseline.time.is_finite() {
        (baseline.time, baseline.time_low, baseline.time_high) = (1.0, 1.0, 1.0);
    }
    let baseline_own: Vec<(String, f64)> = result
        .baseline_vs_knob
        .iter()
        .map(|(k, e)| (k.clone(), e.flip))
        .collect();
    // Pareto rows, as indices into `rows`: the baseline and the settings.
    let mut with_baseline = vec![baseline.clone()];
    with_baseline.extend(points.iter().cloned());
    let front: Vec<usize> = plot::pareto_front(&with_baseline)
        .into_iter()
        .map(|i| i + 1)
        .collect();
    let what = format!(
        "{}, {}x{} on {}",
        scene.path.display(),
        opts.at.width,
        opts.at.height,
        device.adapter.name
    );
    write_text(&files[0], &sweep::csv(&result.rows), opts.force)?;
    write_text(
        &files[1],
        &sweep::markdown(&result.rows, &front),
        opts.force,
    )?;
    let mut plots = Vec::new();
    for (cost, path) in [
        (plot::Cost::Time, &files[2]),
        (plot::Cost::Evals, &files[3]),
    ] {
        let title = match cost {
            plot::Cost::Time => format!("{what}: FLIP against time"),
            plot::Cost::Evals => format!("{what}: FLIP against work"),
        };
        plot::draw(
            path,
            &title,
            cost,
            &points,
            &baseline,
            &baseline_own,
            opts.force,
        )?;
        plots.push(std::fs::read(path).with_context(|| format!("reading {}", path.display()))?);
    }
    let html = report::html(&report::Report {
        title: &what,
        sweep: &result,
        front: &front,
        plots: &plots,
    })?;
    write_text(&files[4], &html, opts.force)?;
    println!(
        "{} rows{} in {}: {}",
        result.rows.len(),
        if stopped { " (stopped early)" } else { "" },
        opts.out.display(),
        report::FILES.join(", ")
    );
    if stopped {
        return Err(crate::interrupt::Interrupted("the rows done were kept".into()).into());
    }
    Ok(())
}

fn tune(opts: &crate::cli::TuneOpts, selector: Option<&DeviceSelector>) -> Result<()> {
    use crate::profile::tune;
    let cfg = opts.config()?;
    let scene = load_scene(opts.scene.as_deref())?;
    let source = match &opts.scene {
        Some(p) => {
            std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?
        }
        None => crate::scene::SEED_SOURCE.to_string(),
    };
    if let Some(w) = &opts.write {
        output::check_writable(w, opts.force)?;
    }
    let device = timed_device(selector, cfg.width, cfg.height, "the tuner")?;
    crate::interrupt::install();
    let t = tune::tune(&device, &scene, &cfg, crate::interrupt::flag())?;
    let by = if cfg.by_time() {
        "time on this device"
    } else {
        "evaluations per pixel"
    };
    println!(
        "{} against the all-knobs reference: {}, {}x{} on {}, cheapest by {by}; {} combinations rendered",
        cfg.target,
        scene.path.display(),
        cfg.width,
        cfg.height,
        device.adapter.name,
        t.tried
    );
    println!(
        "{:<14} {:>8} {:>9} {:>9} {:>11} {:>14}",
        "", "FLIP", "PSNR dB", "evals/px", "median ms", "out of steps"
    );
    for (name, m) in [("scene's own", &t.own), ("tuned", &t.tuned)] {
        println!(
            "{name:<14} {:>8.4} {:>9.1} {:>9.1} {:>11.2} {:>14}",
            m.flip,
            m.psnr_db,
            m.evals_per_pixel,
            m.ms,
            format!("{:.2}%, {:.2}%", 100.0 * m.rays_out, 100.0 * m.shadows_out)
        );
    }
    println!(
        "(out of steps: the pixels whose ray, and whose shadow ray, ran out of steps; a \
         combination with more than the scene's own and {:.1}% is not taken)",
        100.0 * tune::MORE_OUT_OF_STEPS
    );
    println!(
        "tuned time × the scene's own: {}",
        crate::profile::sweep::time_cell(&t.ratio)
    );
    let met = t.tuned.trusted_as(&t.own) && cfg.target.met_by(&t.tuned);
    let changed = tune::changed_effects(&scene.file, &t.scene.file);
    println!(
        "paste into the scene:\n    march: {},",
        tune::march_text(&t.scene.file.march)
    );
    for e in &changed {
        println!(
            "    and in effects: {}",
            tune::effect_text(e).unwrap_or_default()
        );
    }
    if !met {
        // The search's own renders met it; a confirming one that does not
        // is said, not passed off.
        return Err(bad_input(format!(
            "the confirming render does not meet {} (FLIP {:.4}, PSNR {:.1} dB, {:.2} ms, \
             {:.2}% of rays and {:.2}% of shadow rays out of steps)",
            cfg.target,
            t.tuned.flip,
            t.tuned.psnr_db,
            t.tuned.ms,
            100.0 * t.tuned.rays_out,
            100.0 * t.tuned.shadows_out
        )));
    }
    if let Some(w) = &opts.write {
        let text = tune::rewrite(&source, &scene.file, &t.scene.file, w)?;
        write_text(w, &text, opts.force)?;
        println!("wrote {}", w.display());
    }
    Ok(())
}

/// Text through a temporary file and a rename, like the PNGs.
fn write_text(path: &std::path::Path, text: &str, force: bool) -> Result<()> {
    use std::io::Write as _;
    output::write_atomically(path, force, |w| Ok(w.write_all(text.as_bytes())?))
}
