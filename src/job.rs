//! The render command's work: the frames of a job (all, or a shard's),
//! where they go (one PNG, a PNG sequence that can resume, or a clip),
//! each rendered whole or in tiles streamed out row by row, with the
//! compositing passes beside them, a progress bar, and Ctrl-C honoured
//! between frames and tiles.

use crate::render::FromScene;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use anyhow::{Context as _, Result};
use indicatif::{ProgressBar, ProgressStyle};

use crate::aov::Buffers;
use crate::clip::Clip;
use crate::error::bad_input;
use crate::output;
use crate::render::params::Params;
use crate::render::{Renderer, Tally};
use crate::scene::Scene;

/// Shard `index` of `count`: frames index, index + count, ... of a
/// sequence (`render --shard I/N`, a farm's job array).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: u32,
    pub count: u32,
}

impl Shard {
    pub fn takes(self, frame: u32) -> bool {
        frame % self.count == self.index
    }
}

/// A render job, checked as far as it can be without a device.
#[derive(Clone, Debug)]
pub struct RenderConfig {
    pub width: u32,
    pub height: u32,
    pub workgroup: [u32; 2],
    pub force: bool,
    /// The output file, or the base name of a sequence's files.
    pub output: PathBuf,
    pub format: crate::clip::Format,
    /// The first frame's time.
    pub time: f32,
    /// The time from one frame to the next (1/fps, or a period over the
    /// frames of a loop).
    pub step: f64,
    /// A sequence (PNG files, or a clip) of this many frames; one frame at
    /// `output` when `None`.
    pub sequence: Option<u32>,
    pub resume: bool,
    pub shard: Option<Shard>,
    pub tile: Option<u32>,
    pub aov: Vec<crate::aov::Aov>,
    pub debug: Option<crate::scene::types::DebugView>,
    /// The frames of this job whose files are there already (found by the
    /// early check; a resumed sequence keeps the whole ones).
    pub existing: Vec<u32>,
}

impl RenderConfig {
    /// How many frames the whole sequence has (a shard renders some).
    pub fn frame_count(&self) -> u32 {
        self.sequence.unwrap_or(1)
    }

    /// The frames this job renders, in order: all, or its shard's.
    pub fn frames(&self) -> impl Iterator<Item = u32> + '_ {
        let (first, step) = self.shard.map_or((0, 1), |s| (s.index, s.count));
        (first..self.frame_count()).step_by(step as usize)
    }

    /// How many frames `frames` gives.
    pub fn frames_in_job(&self) -> u32 {
        let (first, step) = self.shard.map_or((0, 1), |s| (s.index, s.count));
        self.frame_count().saturating_sub(first).div_ceil(step)
    }

    /// The clip's frames a second.
    pub fn fps(&self) -> f64 {
        1.0 / self.step
    }

    /// Frame `i`'s time and file (computed as they are needed: a sequence
    /// of billions of frames allocates nothing up front). A clip's frames
    /// all go to the one file.
    pub fn frame(&self, i: u32) -> (f32, PathBuf) {
        match self.sequence {
            None => (self.time, self.output.clone()),
            Some(_) => (
                (f64::from(self.time) + f64::from(i) * self.step) as f32,
                if self.format.is_clip() {
                    self.output.clone()
                } else {
                    crate::output::sequence_path(&self.output, i)
                },
            ),
        }
    }
}

/// What a job's frames added up to.
#[derive(Default)]
pub struct Done {
    pub tally: Tally,
    pub pixels: u64,
    /// Frames rendered (kept ones of a resumed sequence not counted).
    pub rendered: u32,
    pub kept: u32,
}

/// One rendered frame: its pixels, compositing buffers, and what the GPU
/// said of it.
struct Rendered {
    rgba: Vec<u8>,
    aov: Option<Buffers>,
    line: String,
}

/// The frames a resumed sequence already has (whole PNGs of the right
/// size), checked before anything renders; a file there that is not one
/// is an error naming --resume (or, with --force, rendered again). Only
/// the files found are looked at: a sequence of billions of frames holds
/// nothing per frame.
fn kept_frames(config: &RenderConfig) -> Result<BTreeSet<u32>> {
    let mut kept = BTreeSet::new();
    if !config.resume {
        return Ok(kept);
    }
    for &i in &config.existing {
        let (_, path) = config.frame(i);
        match output::complete_png(&path, config.width, config.height) {
            // A frame is its PNG and its compositing passes: one whose
            // passes are not all there is rendered again, whole.
            Ok(true) if config.aov.iter().all(|a| a.path_beside(&path).is_file()) => {
                kept.insert(i);
            }
            Ok(true) => {}
            Ok(false) | Err(_) if config.force => {}
            Ok(false) => {}
            Err(why) => {
                return Err(bad_input(format!(
                    "--resume: {why}; it is not a frame of this sequence (remove it, or pass \
                     --force to render it again)"
                )))
            }
        }
    }
    Ok(kept)
}

fn progress(total: u64, unit: &str) -> ProgressBar {
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{{bar:30}} {{pos}}/{{len}} {unit} ({{per_sec}}, {{eta}} left)"
        ))
        .expect("a valid template"),
    );
    bar
}

/// What the frames rendered so far counted that makes them less than
/// trustworthy, said once (for a sequence, summed over its frames): at the
/// end, and when Ctrl-C stops the job.
fn say_warnings(done: &Done) {
    for w in done.tally.warnings(done.pixels) {
        let over = if done.rendered > 1 {
            format!(" (over {} frames)", done.rendered)
        } else {
            String::new()
        };
        eprintln!("marcher: warning: {w}{over}");
    }
}

fn interrupted(done: &Done, what: String) -> anyhow::Error {
    say_warnings(done);
    crate::interrupt::Interrupted(what).into()
}

/// Renders the job. `renderer` is of the frame's size, or of one tile.
pub fn run(
    config: &RenderConfig,
    scene: &Scene,
    renderer: &mut Renderer,
    device_name: &str,
) -> Result<Done> {
    let kept = kept_frames(config)?;
    let todo = u64::from(config.frames_in_job()) - kept.len() as u64;
    let mut done = Done {
        kept: kept.len() as u32,
        ..Done::default()
    };
    if done.kept > 0 {
        eprintln!(
            "marcher: --resume: {} of the {} frames are there already",
            done.kept,
            config.frames_in_job()
        );
    }
    let tiles = config.tile.map(|t| tiles_of(config, t));
    let bar = match tiles {
        // A poster's bar counts tiles.
        Some(n) if config.sequence.is_none() => progress(n, "tiles"),
        _ => progress(todo, "frames"),
    };
    let mut clip = match config.format.is_clip() {
        true => Some(Clip::create(&crate::clip::Spec {
            path: &config.output,
            format: config.format,
            width: config.width,
            height: config.height,
            fps: config.fps(),
            force: config.force,
        })?),
        false => None,
    };
    for i in config.frames() {
        if kept.contains(&i) {
            continue;
        }
        if crate::interrupt::requested() {
            bar.abandon();
            return Err(interrupted(
                &done,
                match &clip {
                    Some(_) => format!(
                        "the clip was not written ({} of {} frames were rendered)",
                        done.rendered,
                        config.frame_count()
                    ),
                    None => format!("wrote {} of {todo} frames", done.rendered),
                },
            ));
        }
        let (time, path) = config.frame(i);
        let params = Params::shutter(scene, time, None);
        let rendered = match config.tile {
            Some(t) => render_tiled(config, renderer, &params, t, &path, &bar, &mut done)?,
            None => {
                let frame = renderer
                    .frame_at(&params)
                    .with_context(|| format!("rendering t = {time}"))?;
                done.tally.add(&frame.tally);
                // The first frame a renderer draws also pays for the
                // driver's warm-up (lavapipe compiles each pipeline at its
                // first dispatch): said, so it is not read as the cost.
                let warm_up = if done.rendered == 0 {
                    " (first frame: includes the driver's warm-up)"
                } else {
                    ""
                };
                let line = match frame.gpu_ms {
                    Some(ms) => format!(
                        "GPU {ms:.2} ms{warm_up} on {device_name}: {}",
                        frame
                            .passes
                            .iter()
                            .map(|p| format!("{} {:.2}", p.name, p.ms))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                    None => "this device has no timestamps".into(),
                };
                Rendered {
                    rgba: frame.rgba,
                    aov: frame.aov,
                    line,
                }
            }
        };
        if config.tile.is_none() {
            done.pixels += u64::from(config.width) * u64::from(config.height) * scene.tally_times();
        }
        // A resumed frame rendered again replaces what of it is there (the
        // early check found those files to be this sequence's).
        let replace = config.force || (config.resume && config.existing.contains(&i));
        // The compositing passes first, the PNG last: a frame whose PNG is
        // there has its passes, so `--resume` never keeps half a frame.
        if let Some(buffers) = &rendered.aov {
            for aov in &config.aov {
                let exr = aov.path_beside(&path);
                aov.write(
                    &exr,
                    config.width,
                    config.height,
                    buffers,
                    replace || (config.resume && exr.is_file()),
                )?;
            }
        }
        match clip.as_mut() {
            Some(c) => c.push(&rendered.rgba)?,
            None if config.tile.is_none() => {
                output::write_png(&path, config.width, config.height, &rendered.rgba, replace)?
            }
            None => {}
        }
        done.rendered += 1;
        let what = match &clip {
            Some(_) => format!("frame {i} of {}", config.output.display()),
            None if rendered.aov.is_some() => {
                // The compositing passes' files with it, each named.
                let exrs: Vec<String> = config
                    .aov
                    .iter()
                    .map(|aov| aov.path_beside(&path).display().to_string())
                    .collect();
                format!("wrote {} and {}", path.display(), exrs.join(", "))
            }
            None => format!("wrote {}", path.display()),
        };
        bar.suspend(|| {
            println!(
                "{what} ({}x{}, t = {time:.3} s, {})",
                config.width, config.height, rendered.line
            )
        });
        if config.tile.is_none() || config.sequence.is_some() {
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    say_warnings(&done);
    if let Some(c) = clip {
        c.finish()?;
        println!(
            "wrote {} ({} frames, {}x{}, {})",
            config.output.display(),
            done.rendered,
            config.width,
            config.height,
            fps_text(config.fps())
        );
    }
    Ok(done)
}

/// A frame rate as a person reads it (to the thousandth), with the rate in
/// full where that rounds it: `marcher join --fps` with the full one makes
/// the same clip (a loop's rate is adjusted to fit its period).
pub fn fps_text(fps: f64) -> String {
    let short = format!("{fps:.3}");
    let short = short.trim_end_matches('0').trim_end_matches('.');
    if short.parse::<f64>().ok() == Some(fps) {
        format!("{short} fps")
    } else {
        format!("{short} fps; exactly {fps} for `marcher join --fps`")
    }
}

/// The size of a job's tiles of side `t`: no larger than the image.
pub fn tile_extent(config: &RenderConfig, t: u32) -> [u32; 2] {
    [t.min(config.width), t.min(config.height)]
}

fn tiles_of(config: &RenderConfig, t: u32) -> u64 {
    let [tw, th] = tile_extent(config, t);
    u64::from(config.width.div_ceil(tw)) * u64::from(config.height.div_ceil(th))
}

/// Renders one frame as tiles of `t` x `t` (the renderer's size), a row of
/// tiles at a time, streaming each row of pixels into the PNG at `path` as
/// soon as its row of tiles is in: memory holds one row of tiles, however
/// tall the image. The compositing buffers, where asked for, are gathered
/// whole.
fn render_tiled(
    config: &RenderConfig,
    renderer: &mut Renderer,
    params: &[Params],
    t: u32,
    path: &Path,
    bar: &ProgressBar,
    done: &mut Done,
) -> Result<Rendered> {
    let (w, h) = (config.width, config.height);
    let [tw, th] = tile_extent(config, t);
    let pending = output::Pending::new(path, config.force)?;
    // Unbuffered: the encoder writes whole chunks, and a buffer dropped
    // inside it would lose its last write's error.
    let mut encoder = png::Encoder::new(pending.file(), w, h);
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().with_context(|| pending.writing())?;
    let mut stream = writer.stream_writer().with_context(|| pending.writing())?;
    let mut aov = (!config.aov.is_empty()).then(|| Buffers {
        albedo: vec![[0.0; 4]; (w as usize) * (h as usize)],
        geometry: vec![[0.0; 4]; (w as usize) * (h as usize)],
    });
    let mut gpu_ms = 0.0;
    let mut timed = true;
    for ty in 0..h.div_ceil(th) {
        let rows = th.min(h - ty * th) as usize;
        let mut strip = vec![0u8; w as usize * rows * 4];
        for tx in 0..w.div_ceil(tw) {
            if crate::interrupt::requested() {
                bar.abandon();
                return Err(interrupted(
                    done,
                    format!(
                        "`{}` was not written (a poster is written whole)",
                        path.display()
                    ),
                ));
            }
            let (x0, y0) = (tx * tw, ty * th);
            let tiled: Vec<Params> = params.iter().map(|p| p.tile([x0, y0], [w, h])).collect();
            let frame = renderer
                .frame_at(&tiled)
                .with_context(|| format!("rendering the tile at ({x0}, {y0})"))?;
            done.tally.add(&frame.tally);
            log::debug!("poster: the tile at ({x0}, {y0}) is rendered");
            let cols = tw.min(w - x0) as usize;
            // The pixels the tally counted over: the tile's own (an
            // interrupted poster's shares are of what was rendered).
            done.pixels += (cols * rows) as u64 * params.len() as u64;
            match frame.gpu_ms {
                Some(ms) => gpu_ms += ms,
                None => timed = false,
            }
            for r in 0..rows {
                let from = r * tw as usize * 4;
                let to = (r * w as usize + x0 as usize) * 4;
                strip[to..to + cols * 4].copy_from_slice(&frame.rgba[from..from + cols * 4]);
            }
            if let (Some(all), Some(tile)) = (aov.as_mut(), frame.aov.as_ref()) {
                for r in 0..rows {
                    let from = r * tw as usize;
                    let to = (y0 as usize + r) * w as usize + x0 as usize;
                    all.albedo[to..to + cols].copy_from_slice(&tile.albedo[from..from + cols]);
                    all.geometry[to..to + cols].copy_from_slice(&tile.geometry[from..from + cols]);
                }
            }
            if config.sequence.is_none() {
                bar.inc(1);
            }
        }
        std::io::Write::write_all(&mut stream, &strip).with_context(|| pending.writing())?;
    }
    stream.finish().with_context(|| pending.writing())?;
    writer.finish().with_context(|| pending.writing())?;
    pending.commit()?;
    let tiles = tiles_of(config, t);
    Ok(Rendered {
        rgba: Vec::new(),
        aov,
        line: if timed {
            format!(
                "{tiles} {} of {tw}x{th}, GPU {gpu_ms:.2} ms in all",
                if tiles == 1 { "tile" } else { "tiles" }
            )
        } else {
            format!(
                "{tiles} {} of {tw}x{th}",
                if tiles == 1 { "tile" } else { "tiles" }
            )
        },
    })
}

#[cfg(test)]
mod fps_tests {
    #[test]
    fn a_rate_reads_rounded_with_the_full_one_where_it_rounds() {
        assert_eq!(super::fps_text(30.0), "30 fps");
        assert_eq!(super::fps_text(23.976), "23.976 fps");
        assert_eq!(
            super::fps_text(12.000000333930421),
            "12 fps; exactly 12.000000333930421 for `marcher join --fps`"
        );
    }
}
