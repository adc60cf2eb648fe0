//! Command-line options, turned into a validated `Config` before any Vulkan
//! work, so that a bad flag never costs a device start-up.

use std::path::PathBuf;

use anyhow::Result;
use clap::{Parser, Subcommand};

use crate::error::bad_input;
use crate::job::{RenderConfig, Shard};
use crate::output;
use crate::profile::knob::{Knob, Value};
use crate::view::PresentPath;
use crate::vulkan::DeviceSelector;

#[derive(Parser, Debug)]
#[command(
    name = "marcher",
    version,
    about = "A ray-marching renderer for SDF scenes, on Vulkan compute"
)]
pub struct Opts {
    /// Device to use: an index or part of a name, as `marcher devices` lists them.
    #[arg(long, global = true, value_name = "NAME|INDEX")]
    pub device: Option<DeviceSelector>,

    /// A folder to look in for a scene's `Glsl` files when they are not in
    /// the scene's own (repeatable, searched in order, under the same
    /// rules: no `..`, no absolute names, no symbolic link out).
    #[arg(long = "glsl-path", global = true, value_name = "FOLDER")]
    pub glsl_path: Vec<std::path::PathBuf>,

    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Render a scene (the seed scene by default) headless to a PNG, a numbered PNG sequence or
    /// a clip (GIF, MP4, WebM).
    Render(RenderOpts),
    /// Join PNG frames (a sequence, or the shards of one) into a clip: GIF, MP4 or WebM.
    Join(JoinOpts),
    /// List the Vulkan devices with their type, API version and timestamp support.
    Devices,
    /// Render every scene in a folder to a thumbnail each (docs/gallery.md).
    Gallery(GalleryOpts),
    /// Open a scene in a window with a control panel (borderless fullscreen unless --windowed).
    View(ViewOpts),
    /// Time every pass of a scene over many frames (GPU timestamps).
    Profile(ProfileOpts),
    /// What accuracy costs in time: sweep each accuracy knob against a reference render.
    Sweep(SweepOpts),
    /// The cheapest accuracy settings that meet an error target (or the most accurate within a
    /// time budget), confirmed by rendering them; prints the `march:` block to paste.
    Tune(TuneOpts),
    /// Plain sphere tracing against the fast method, in interleaved rounds: time, evaluations
    /// and error against a reference, per scene.
    Bench(BenchOpts),
    /// Check a scene's invariants (Lipschitz bounds, finite values, exhausted rays, precision,
    /// stability): one line each, exit 1 when one fails.
    Check(CheckOpts),
    /// Compare two PNGs of one size: mean and 99th-percentile difference in levels, the share
    /// of pixels more than 2 levels off, FLIP; exit 1 past the tolerance.
    Diff(DiffOpts),
}

#[derive(clap::Args, Debug)]
pub struct DiffOpts {
    /// The picture to judge.
    pub test: PathBuf,
    /// The picture it should be.
    pub reference: PathBuf,
    /// Write the FLIP heatmap of the difference here (a PNG, never over a file unless --force).
    #[arg(long)]
    pub heatmap: Option<PathBuf>,
    /// The most mean difference allowed, in levels of 255 (the goldens' portable tolerance).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub max_mean: f64,
    /// The most 99th-percentile difference allowed, in levels.
    #[arg(long, default_value_t = 12.0, allow_negative_numbers = true)]
    pub max_p99: f64,
    /// Overwrite an existing heatmap.
    #[arg(long)]
    pub force: bool,
}

#[derive(clap::Args, Debug)]
pub struct CheckOpts {
    /// Scene file (RON); the built-in seed scene when absent.
    pub scene: Option<PathBuf>,
    #[command(flatten)]
    pub at: At320x180,
    /// Print JSON instead of lines.
    #[arg(long)]
    pub json: bool,
}

impl CheckOpts {
    pub fn config(&self) -> Result<crate::check::CheckConfig> {
        self.at.check()?;
        Ok(crate::check::CheckConfig {
            width: self.at.width,
            height: self.at.height,
            time: self.at.time,
        })
    }
}

#[derive(clap::Args, Debug)]
pub struct ViewOpts {
    /// Scene file (RON), watched and reloaded on save; the built-in seed scene when absent.
    pub scene: Option<PathBuf>,
    /// A window of WIDTHxHEIGHT instead of borderless fullscreen.
    #[arg(long, value_parser = parse_size)]
    pub windowed: Option<[u32; 2]>,
    /// `off` presents without waiting for the display (mailbox or immediate where offered).
    #[arg(long, default_value = "on", value_enum)]
    pub vsync: Switch,
    /// Render at this fraction of the window and scale up (0.1 to 1).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub scale: f32,
    /// Scene time to start at, in seconds (the other commands' default, so
    /// the first frame is `marcher render`'s picture).
    #[arg(long, default_value_t = DEFAULT_TIME, allow_negative_numbers = true)]
    pub time: f32,
    /// Start with time stopped (Space resumes).
    #[arg(long)]
    pub paused: bool,
    /// The camera to start with: the scene's own, free-flying (WASD, Q/E) or orbiting.
    #[arg(long, value_enum, default_value = "scene")]
    pub camera: crate::view::CameraMode,
    /// Start with the panel hidden (Tab or F1 shows it).
    #[arg(long)]
    pub no_panel: bool,
    /// For scripts and tests: exit after this many frames.
    #[arg(long, allow_negative_numbers = true)]
    pub frames: Option<u64>,
    /// For scripts and tests: write the last frame to this PNG before exiting.
    #[arg(long)]
    pub screenshot: Option<PathBuf>,
    /// For scripts and tests: ask for a new window size at a frame, FRAME:WIDTHxHEIGHT (repeatable).
    #[arg(long, value_parser = parse_resize)]
    pub resize_at: Vec<(u64, u32, u32)>,
    /// For scripts and tests: exit a few frames after this many successful reloads.
    #[arg(long, allow_negative_numbers = true)]
    pub exit_after_reloads: Option<u32>,
    /// For scripts and tests: print median frame times, resident memory (after warm-up and at
    /// exit) and the camera's eye and view direction at exit.
    #[arg(long)]
    pub report: bool,
    /// How frames reach the window: `direct` has the compute pass write the swapchain image (needs
    /// storage-capable swapchain images and --scale 1), `blit` copies (and scales) the renderer's
    /// image; `auto` is direct where it can be.
    #[arg(long, default_value = "auto", value_enum)]
    pub present: PresentPath,
    /// Show a debug view instead of the picture: `steps` (the primary ray's steps as a heat ramp),
    /// `exhausted` (rays out of steps: red shown as background, yellow shaded as hits), `normals`
    /// (as RGB), `nan` (non-finite colours magenta, rays that met a non-finite distance cyan).
    #[arg(long, value_enum)]
    pub debug: Option<crate::scene::types::DebugView>,
}

/// A flag that is on or off.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Switch {
    On,
    Off,
}

fn parse_size(s: &str) -> Result<[u32; 2], String> {
    let bad = || format!("`{s}` is not a size; write WIDTHxHEIGHT, such as 1280x720");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h): (u32, u32) = (
        w.trim().parse().map_err(|_| bad())?,
        h.trim().parse().map_err(|_| bad())?,
    );
    if w == 0 || h == 0 {
        return Err(format!("the size `{s}` is empty"));
    }
    use crate::interface::limits::{MAX_WINDOW_PIXELS, MAX_WINDOW_SIDE};
    if w > MAX_WINDOW_SIDE || h > MAX_WINDOW_SIDE {
        return Err(format!(
            "the window size `{s}` has a side over {MAX_WINDOW_SIDE} pixels, more than windows \
             and Vulkan images are made with"
        ));
    }
    if u64::from(w) * u64::from(h) > MAX_WINDOW_PIXELS {
        return Err(format!(
            "the window size `{s}` is {} million pixels; at most {} million (an 8K screen is 33)",
            u64::from(w) * u64::from(h) / 1_000_000,
            MAX_WINDOW_PIXELS / 1_000_000
        ));
    }
    Ok([w, h])
}

fn parse_resize(s: &str) -> Result<(u64, u32, u32), String> {
    let bad = || format!("`{s}`: write FRAME:WIDTHxHEIGHT, such as 30:200x100");
    let (f, size) = s.split_once(':').ok_or_else(bad)?;
    let frame: u64 = f.trim().parse().map_err(|_| bad())?;
    let [w, h] = parse_size(size)?;
    Ok((frame, w, h))
}

impl ViewOpts {
    pub fn into_config(self, device: Option<DeviceSelector>) -> Result<crate::view::ViewConfig> {
        if !(self.scale.is_finite() && (0.1..=1.0).contains(&self.scale)) {
            return Err(bad_input(format!(
                "--scale {} must be from 0.1 to 1",
                self.scale
            )));
        }
        if !self.time.is_finite() {
            return Err(bad_input("--time must be a number of seconds within float32's range (below 3.4e38 either way)"));
        }
        if self.frames == Some(0) {
            return Err(bad_input("--frames must be at least 1"));
        }
        let present = self.present;
        if present == PresentPath::Direct && self.scale != 1.0 {
            return Err(bad_input(format!(
                "--present direct writes the window's own image, at its size; it cannot render at \
                 --scale {} (use --present blit or auto)",
                self.scale
            )));
        }
        Ok(crate::view::ViewConfig {
            scene: self.scene,
            windowed: self.windowed.map(|[w, h]| (w, h)),
            vsync: self.vsync == Switch::On,
            scale: self.scale,
            frames: self.frames,
            screenshot: self.screenshot,
            panel: !self.no_panel,
            time: self.time,
            paused: self.paused,
            camera: self.camera,
            resize_at: self.resize_at,
            exit_after_reloads: self.exit_after_reloads,
            report: self.report,
            present,
            device,
            debug: self.debug,
        })
    }
}

#[derive(clap::Args, Debug)]
pub struct ProfileOpts {
    /// Scene file (RON); the built-in seed scene when absent.
    pub scene: Option<PathBuf>,
    #[command(flatten)]
    pub at: At640x360,
    /// Timed frames.
    #[arg(long, default_value_t = 20, allow_negative_numbers = true)]
    pub frames: u32,
    /// Untimed frames first.
    #[arg(long, default_value_t = 3, allow_negative_numbers = true)]
    pub warmup: u32,
    /// Workgroup sizes, comma separated (8x8,16x8,...): a table of pass times per size.
    #[arg(long, default_value = "8x8", value_delimiter = ',', value_parser = parse_workgroup)]
    pub workgroup: Vec<[u32; 2]>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Leave out an effect the scene lists, to see what it costs (repeatable).
    #[arg(long, value_name = "EFFECT", value_enum)]
    pub without: Vec<crate::scene::types::EffectKind>,
}

#[derive(clap::Args, Debug)]
pub struct BenchOpts {
    /// Scene files (RON); the seed and scenes/{blend,fractal,infinite,mirrors}.ron when absent.
    pub scenes: Vec<PathBuf>,
    #[command(flatten)]
    pub at: At640x360,
    /// Timed frames per method in each round.
    #[arg(long, default_value_t = 5, allow_negative_numbers = true)]
    pub frames: u32,
    /// Rounds, each timing plain then fast.
    #[arg(long, default_value_t = 4, allow_negative_numbers = true)]
    pub rounds: u32,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

impl BenchOpts {
    pub fn config(&self) -> Result<crate::profile::bench::BenchConfig> {
        self.at.check()?;
        if self.frames == 0 || self.rounds == 0 {
            return Err(bad_input("--frames and --rounds must be at least 1"));
        }
        at_most_timed("--frames", u64::from(self.frames) * u64::from(self.rounds))?;
        Ok(crate::profile::bench::BenchConfig {
            width: self.at.width,
            height: self.at.height,
            time: self.at.time,
            frames: self.frames,
            rounds: self.rounds,
            workgroup: crate::render::DEFAULT_WORKGROUP,
        })
    }
}

#[derive(clap::Args, Debug)]
pub struct SweepOpts {
    /// Scene file (RON); the built-in seed scene when absent.
    pub scene: Option<PathBuf>,
    /// Folder for sweep.csv, sweep.md, sweep.png, sweep-evals.png and report.html (made if missing).
    #[arg(short, long, default_value = "sweep")]
    pub out: PathBuf,
    #[command(flatten)]
    pub at: At320x180,
    /// Timed frames per setting in each round (the fastest is its time there).
    #[arg(long, default_value_t = 3, allow_negative_numbers = true)]
    pub frames: u32,
    /// Rounds every setting is timed in, interleaved with the baseline (5 or more give each
    /// time a 90% interval).
    #[arg(long, default_value_t = 5, allow_negative_numbers = true)]
    pub rounds: u32,
    /// Rounds a setting is timed in at most: one whose interval is wider than ±5% is timed in
    /// another round, up to this many.
    #[arg(long, default_value_t = 15, allow_negative_numbers = true)]
    pub max_rounds: u32,
    /// Knobs to sweep, comma separated; every one the scene uses when absent.
    #[arg(long, value_delimiter = ',', value_enum)]
    pub knobs: Vec<crate::profile::sweep::Knob>,
    /// Values for a knob: KNOB=V1,V2,... (repeatable).
    #[arg(long)]
    pub values: Vec<String>,
    /// A range for a knob: KNOB=LOW..HIGH, six steps spaced evenly on a log scale (repeatable).
    #[arg(long)]
    pub range: Vec<String>,
    /// Overwrite existing results.
    #[arg(long)]
    pub force: bool,
}

#[derive(clap::Args, Debug)]
pub struct TuneOpts {
    /// Scene file (RON); the built-in seed scene when absent.
    pub scene: Option<PathBuf>,
    /// The error to meet against the all-knobs reference: flip=0.02 (mean FLIP at most) or
    /// psnr=40 (dB at least).
    #[arg(
        long,
        required_unless_present = "budget_ms",
        conflicts_with = "budget_ms"
    )]
    pub target: Option<String>,
    /// Instead of --target: the most accurate settings whose frame takes at most this many
    /// milliseconds on this device.
    #[arg(long, allow_negative_numbers = true)]
    pub budget_ms: Option<f64>,
    /// What "cheapest" is: GPU time here, or distance evaluations per pixel (the same on any
    /// device).
    #[arg(long, value_enum, default_value_t = crate::profile::tune::By::Time)]
    pub by: crate::profile::tune::By,
    #[command(flatten)]
    pub at: At320x180,
    /// Timed frames per measurement (the fastest counts).
    #[arg(long, default_value_t = 3, allow_negative_numbers = true)]
    pub frames: u32,
    /// Rounds of the confirming comparison with the scene's own settings.
    #[arg(long, default_value_t = 5, allow_negative_numbers = true)]
    pub rounds: u32,
    /// Also write a copy of the scene with the tuned settings to this new file.
    #[arg(long, value_name = "NEW.ron")]
    pub write: Option<PathBuf>,
    /// Let --write replace an existing file.
    #[arg(long)]
    pub force: bool,
}

impl TuneOpts {
    pub fn config(&self) -> Result<crate::profile::tune::TuneConfig> {
        use crate::profile::tune::{parse_target, By, Target, TuneConfig};
        self.at.check()?;
        let target = match (&self.target, self.budget_ms) {
            (Some(t), _) => parse_target(t)?,
            (None, Some(ms)) if ms.is_finite() && ms > 0.0 => Target::BudgetMs(ms),
            (None, Some(ms)) => {
                return Err(bad_input(format!(
                    "--budget-ms {ms}: give a positive number of milliseconds"
                )))
            }
            (None, None) => {
                return Err(bad_input(
                    "give --target flip=0.02 (or psnr=40) or --budget-ms",
                ))
            }
        };
        if matches!(target, Target::BudgetMs(_)) && self.by == By::Evals {
            return Err(bad_input(
                "--budget-ms is a time on this device; --by evals goes with --target",
            ));
        }
        if self.frames == 0 || self.rounds == 0 {
            return Err(bad_input("--frames and --rounds must be at least 1"));
        }
        at_most_timed("--frames", u64::from(self.frames) * 1000)?;
        at_most_timed(
            "--rounds",
            u64::from(self.rounds) * u64::from(self.frames) * 3,
        )?;
        Ok(TuneConfig {
            width: self.at.width,
            height: self.at.height,
            time: self.at.time,
            target,
            by: self.by,
            frames: self.frames,
            rounds: self.rounds,
        })
    }
}

#[derive(clap::Args, Debug)]
pub struct GalleryOpts {
    /// Folder of scene files (*.ron).
    #[arg(long, default_value = "scenes")]
    pub scenes: PathBuf,
    /// Folder the thumbnails go to, as NAME.png.
    #[arg(short, long, default_value = "docs/gallery")]
    pub out: PathBuf,
    #[command(flatten)]
    pub at: At320x180,
    /// Overwrite existing thumbnails.
    #[arg(long)]
    pub force: bool,
}

/// A gallery job: each scene file and its thumbnail.
#[derive(Clone, Debug)]
pub struct GalleryConfig {
    pub width: u32,
    pub height: u32,
    pub time: f32,
    pub force: bool,
    pub jobs: Vec<(PathBuf, PathBuf)>,
}

impl GalleryOpts {
    pub fn into_config(self) -> Result<GalleryConfig> {
        self.at.check()?;
        let entries = std::fs::read_dir(&self.scenes).map_err(|e| {
            bad_input(format!(
                "cannot read the scene folder `{}`: {e}",
                self.scenes.display()
            ))
        })?;
        let mut scenes: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "ron"))
            .collect();
        scenes.sort();
        if scenes.is_empty() {
            return Err(bad_input(format!(
                "`{}` holds no scene files (*.ron)",
                self.scenes.display()
            )));
        }
        let mut jobs = Vec::new();
        for scene in scenes {
            let name = scene
                .file_stem()
                .unwrap_or_default()
                .to_string_lossy()
                .into_owned();
            let out = self.out.join(format!("{name}.png"));
            output::check_writable(&out, self.force)?;
            jobs.push((scene, out));
        }
        Ok(GalleryConfig {
            width: self.at.width,
            height: self.at.height,
            time: self.at.time,
            force: self.force,
            jobs,
        })
    }
}

#[derive(clap::Args, Debug)]
pub struct RenderOpts {
    /// Scene file (RON); the built-in seed scene when absent.
    pub scene: Option<PathBuf>,
    /// Output: a .png (with a sequence, frames go beside it as NAME_0000.png, NAME_0001.png,
    /// ...), or a clip: .gif (encoded here), .mp4 or .webm (through ffmpeg).
    #[arg(short, long, default_value = "frame.png")]
    pub output: PathBuf,
    #[command(flatten)]
    pub at: At1280x720,
    /// Render a sequence of this many frames.
    #[arg(long, allow_negative_numbers = true, conflicts_with_all = ["seconds", "looped"])]
    pub frames: Option<u32>,
    /// Render a sequence this many seconds long (at --fps).
    #[arg(long, allow_negative_numbers = true, conflicts_with = "looped")]
    pub seconds: Option<f64>,
    /// Render exactly one period of the scene's motions (the seed's: 4 pi seconds), so the clip
    /// loops without a jump; the frame rate is adjusted by under half a frame per period.
    #[arg(long = "loop")]
    pub looped: bool,
    /// Frames per second of the sequence (its time step is 1/fps).
    #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
    pub fps: f64,
    /// Overwrite existing files.
    #[arg(long)]
    pub force: bool,
    /// Continue a PNG sequence: frames already there (whole, of this size) are kept, not
    /// rendered again.
    #[arg(long)]
    pub resume: bool,
    /// Render only the frames whose index is I modulo N (I from 0), for N machines sharing a
    /// sequence: `--shard 3/8`.
    #[arg(long, value_name = "I/N", value_parser = parse_shard)]
    pub shard: Option<Shard>,
    /// Render each frame in tiles of N x N pixels, streaming the PNG out row by row: an image
    /// larger than the device can hold at once (a poster).
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    pub tile: Option<u32>,
    /// Also write these passes beside each PNG as 32-bit float OpenEXR, for compositing:
    /// `depth` (linear depth along the view, inf where rays miss), `normal` (world-space unit
    /// normal, 0 where they miss), `albedo` (base colour, alpha 0 where they miss).
    #[arg(long, value_delimiter = ',', value_enum)]
    pub aov: Vec<crate::aov::Aov>,
    /// Compute workgroup size, WIDTHxHEIGHT.
    #[arg(long, default_value = "8x8", value_parser = parse_workgroup)]
    pub workgroup: [u32; 2],
    /// Show a debug view instead of the picture: `steps` (the primary ray's steps as a heat ramp),
    /// `exhausted` (rays out of steps: red shown as background, yellow shaded as hits), `normals`
    /// (as RGB), `nan` (non-finite colours magenta, rays that met a non-finite distance cyan).
    #[arg(long, value_enum)]
    pub debug: Option<crate::scene::types::DebugView>,
}

/// Frames whose index is `index` modulo `count`.
fn parse_shard(s: &str) -> Result<Shard, String> {
    let bad = || format!("`{s}` is not a shard; write I/N with 0 <= I < N, such as 3/8");
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let index: u32 = i.trim().parse().map_err(|_| bad())?;
    let count: u32 = n.trim().parse().map_err(|_| bad())?;
    if count == 0 {
        return Err(format!("`{s}`: N is the number of shards, at least 1"));
    }
    if index >= count {
        return Err(format!(
            "`{s}`: shard I counts from 0, so it is below N ({count})"
        ));
    }
    Ok(Shard { index, count })
}

#[derive(clap::Args, Debug)]
pub struct JoinOpts {
    /// The frames, in order (a shell glob such as `out/orbit_*.png` sorts them).
    #[arg(required = true)]
    pub frames: Vec<PathBuf>,
    /// The clip: .gif, .mp4 or .webm.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Frames per second.
    #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
    pub fps: f64,
    /// Overwrite an existing clip.
    #[arg(long)]
    pub force: bool,
}

impl JoinOpts {
    pub fn check(&self) -> Result<crate::clip::Format> {
        let format = crate::clip::Format::of(&self.output)?;
        if !format.is_clip() {
            return Err(bad_input(format!(
                "-o `{}`: join makes a clip (.gif, .mp4 or .webm), not a PNG",
                self.output.display()
            )));
        }
        check_fps(self.fps)?;
        output::check_writable(&self.output, self.force)?;
        Ok(format)
    }
}

/// A frame rate a clip can hold: from `MIN_FPS` (a GIF's longest delay is
/// 655 s) to `MAX_FPS`, said as written (1e-300 is not called 0).
fn check_fps(fps: f64) -> Result<()> {
    use crate::interface::limits::{MAX_FPS, MIN_FPS};
    if !(fps.is_finite() && (MIN_FPS..=MAX_FPS).contains(&fps)) {
        return Err(bad_input(format!(
            "--fps {} must be from {MIN_FPS} to {MAX_FPS} frames a second",
            crate::scene::validate::number(fps)
        )));
    }
    Ok(())
}

fn parse_workgroup(s: &str) -> Result<[u32; 2], String> {
    let bad = || format!("`{s}` is not a workgroup size; write WIDTHxHEIGHT, such as 16x8");
    let (x, y) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let x: u32 = x.trim().parse().map_err(|_| bad())?;
    let y: u32 = y.trim().parse().map_err(|_| bad())?;
    if x == 0 || y == 0 {
        return Err(format!(
            "the workgroup `{s}` is empty; both sides must be at least 1"
        ));
    }
    Ok([x, y])
}

impl RenderOpts {
    /// Checks the flags against each other and the scene (whose period a
    /// loop needs), and that the output can be written.
    pub fn into_config(self, scene: &crate::scene::Scene) -> Result<RenderConfig> {
        use crate::clip::Format;
        self.at.check()?;
        check_fps(self.fps)?;
        let format = Format::of(&self.output)?;
        let fps = self.fps;
        let mut step = 1.0 / fps;
        let sequence = match (self.frames, self.seconds, self.looped) {
            (Some(0), ..) => return Err(bad_input("--frames must be at least 1")),
            (Some(n), ..) => Some(n),
            (None, Some(s), _) => {
                let n = s * fps;
                if !(s.is_finite() && s > 0.0) || n.round() < 1.0 || n > f64::from(u32::MAX) {
                    return Err(bad_input(format!(
                        "--seconds {s} at --fps {fps} is not a number of frames from 1 to {}",
                        u32::MAX
                    )));
                }
                Some(n.round() as u32)
            }
            (None, None, true) => {
                let period = crate::scene::motion::period(&scene.file).map_err(|why| {
                    let readers = scene.time_readers();
                    let why = match (&why, readers.first()) {
                        (crate::scene::motion::NoLoop::Still, Some(file)) => format!(
                            "what moves in it is `{}`, which reads iTime, and the period of a \
                             Glsl file's motion is not known",
                            file.display()
                        ),
                        _ => why.describe(fps),
                    };
                    bad_input(format!(
                        "--loop: {} has no period to loop: {why}; give --frames or --seconds",
                        scene.path.display(),
                    ))
                })?;
                for file in scene.time_readers() {
                    eprintln!(
                        "marcher: warning: `{}` reads iTime, whose period --loop cannot know: \
                         the loop closes for the scene's motions ({period:.3} s), and the file's \
                         own only if it repeats in that time",
                        file.display()
                    );
                }
                let n = (period * fps).round().max(1.0);
                if n > f64::from(u32::MAX) {
                    return Err(bad_input(format!(
                        "--loop: one period ({period:.3} s) at --fps {fps} is more than {} frames",
                        u32::MAX
                    )));
                }
                step = period / n;
                Some(n as u32)
            }
            (None, None, false) => None,
        };
        if format.is_clip() && sequence.is_none() {
            return Err(bad_input(format!(
                "-o `{}` is a clip: give its length with --frames, --seconds or --loop",
                self.output.display()
            )));
        }
        if let Some(shard) = self.shard {
            if sequence.is_none() || format.is_clip() {
                return Err(bad_input(format!(
                    "--shard {}/{} splits a PNG sequence (give --frames, --seconds or --loop and \
                     -o NAME.png); join the frames into a clip with `marcher join`",
                    shard.index, shard.count
                )));
            }
            if let Some(n) = sequence.filter(|&n| shard.index >= n) {
                return Err(bad_input(format!(
                    "--shard {}/{} takes no frame of a sequence of {n} (shard I takes frames I, \
                     I + N, ...); use at most {n} shards",
                    shard.index, shard.count
                )));
            }
        }
        if self.resume && (sequence.is_none() || format.is_clip()) {
            return Err(bad_input(
                "--resume continues a PNG sequence (--frames, --seconds or --loop with -o \
                 NAME.png); a single image or a clip is written whole",
            ));
        }
        if let Some(t) = self.tile {
            if t == 0 {
                return Err(bad_input("--tile 0: a tile is at least 1 pixel a side"));
            }
            if format.is_clip() {
                return Err(bad_input(
                    "--tile renders PNG images in tiles; a clip's frames are rendered whole",
                ));
            }
        }
        if !self.aov.is_empty() && format.is_clip() {
            return Err(bad_input(
                "--aov writes OpenEXR files beside PNG frames; give -o NAME.png",
            ));
        }
        let mut config = RenderConfig {
            width: self.at.width,
            height: self.at.height,
            workgroup: self.workgroup,
            force: self.force,
            output: self.output,
            format,
            time: self.at.time,
            step,
            sequence,
            resume: self.resume,
            shard: self.shard,
            tile: self.tile,
            aov: self.aov,
            debug: self.debug,
            existing: Vec::new(),
        };
        if let Some(n) = config.sequence {
            // Every frame's time must be a number the scene can be
            // evaluated at: the last is the largest.
            let last = f64::from(config.time) + f64::from(n - 1) * config.step;
            if last.is_nan() || last.abs() >= f64::from(f32::MAX) {
                return Err(bad_input(format!(
                    "{n} frames at --fps {} from --time {} reach t = {last:e} s, beyond what \
                     a scene's time can be",
                    config.fps(),
                    config.time
                )));
            }
            // Frames a step apart must be different instants in float32,
            // at the end as at the start (where it is coarsest): a step of
            // at least float32's spacing there (so no two frames are one).
            let instant = |t: f64| t as f32;
            let same = |t: f64| instant(t) == instant(t - config.step);
            let coarsest = last.abs().max(f64::from(config.time).abs());
            if n > 1
                && (same(f64::from(config.time) + config.step)
                    || same(last)
                    || config.step < f32_spacing(coarsest))
            {
                let at = if last.abs() > f64::from(config.time).abs() {
                    last
                } else {
                    f64::from(config.time)
                };
                return Err(bad_input(format!(
                    "at t = {at:e} s, frames {:e} s apart (--fps {}) are the same instant in \
                     float32, or unevenly apart (float32's spacing there is {:e} s); start nearer \
                     0 (--time) or take fewer frames a second",
                    config.step,
                    config.fps(),
                    f32_spacing(coarsest)
                )));
            }
        }
        // Motion blur's times, each frame's, must be apart in float32 too.
        if let Some((shutter, samples)) = scene.motion_blur() {
            let (shutter, samples) = (f64::from(shutter), f64::from(samples));
            let n = config.sequence.unwrap_or(1);
            let last = f64::from(config.time) + f64::from(n.saturating_sub(1)) * config.step;
            let coarsest = last.abs().max(f64::from(config.time).abs()) + shutter;
            if shutter / samples < 4.0 * f32_spacing(coarsest) {
                return Err(bad_input(format!(
                    "at t = {coarsest:.3e} s, float32's spacing is {:e} s: motion blur's {samples} \
                     times {:.3e} s apart would land on a few instants; start nearer 0 (--time) \
                     or take a longer shutter or fewer samples",
                    f32_spacing(coarsest),
                    shutter / samples
                )));
            }
        }
        match (config.sequence, config.format.is_clip()) {
            (Some(n), false) => {
                let shard = config.shard;
                let takes = |i| shard.is_none_or(|s| s.takes(i));
                config.existing = output::check_sequence_writable(
                    &config.output,
                    n,
                    takes,
                    config.force || config.resume,
                )?;
            }
            _ => output::check_writable(&config.output, config.force)?,
        }
        // Every frame's compositing passes are checked now too, as its
        // PNG is: a frame is its PNG and its passes.
        // (`--aov depth,depth` asks for one depth pass.)
        let mut asked = Vec::new();
        config.aov.retain(|a| {
            let first = !asked.contains(a);
            asked.push(*a);
            first
        });
        match config.sequence {
            None => {
                for aov in &config.aov {
                    output::check_writable(&aov.path_beside(&config.output), config.force)?;
                }
            }
            Some(n) if !config.format.is_clip() => {
                let shard = config.shard;
                for aov in &config.aov {
                    output::check_frames_writable(
                        |i| aov.path_beside(&output::sequence_path(&config.output, i)),
                        n,
                        |i| shard.is_none_or(|s| s.takes(i)),
                        config.force || config.resume,
                    )?;
                }
            }
            Some(_) => {}
        }
        Ok(config)
    }
}

/// The most frames `profile` and `sweep` time per setting: a measurement,
/// not a soak (at lavapipe's seed frame rate, about an hour).
pub const MAX_TIMED_FRAMES: u64 = 100_000;

fn at_most_timed(flag: &str, n: u64) -> Result<()> {
    if n > MAX_TIMED_FRAMES {
        return Err(bad_input(format!(
            "{flag} {n} is more than a measurement needs; at most {MAX_TIMED_FRAMES}"
        )));
    }
    Ok(())
}

/// Options for the image size and the scene time a command renders at,
/// as a type per default size (`At320x180` and so on): a default written
/// on one shared struct would be every command's, and clap keeps one
/// default for all the instances of a generic one.
macro_rules! at_options {
    ($($name:ident: $w:literal x $h:literal),* $(,)?) => {$(
        #[derive(clap::Args, Debug, Clone, Copy)]
        pub struct $name {
            /// Image width in pixels.
            #[arg(long, default_value_t = $w, allow_negative_numbers = true)]
            pub width: u32,
            /// Image height in pixels.
            #[arg(long, default_value_t = $h, allow_negative_numbers = true)]
            pub height: u32,
            /// Scene time in seconds (every frame `profile` and `bench` time is of this
            /// instant; `render`'s sequences start at it).
            #[arg(long, default_value_t = DEFAULT_TIME, allow_negative_numbers = true)]
            pub time: f32,
        }

        impl $name {
            /// Refuses an empty image or a time that is not a number.
            pub fn check(&self) -> Result<()> {
                size_and_time(self.width, self.height, self.time)
            }
        }
    )*};
}

at_options! {
    At320x180: 320 x 180,
    At640x360: 640 x 360,
    At1280x720: 1280 x 720,
}

/// float32's spacing at `t`: the step to the next float32 above |t|.
fn f32_spacing(t: f64) -> f64 {
    let f = t.abs() as f32;
    f64::from(f32::from_bits(f.to_bits() + 1) - f)
}

/// The scene time every command starts at unless `--time` says otherwise.
pub const DEFAULT_TIME: f32 = 1.0;

fn size_and_time(width: u32, height: u32, time: f32) -> Result<()> {
    if width == 0 || height == 0 {
        return Err(bad_input(format!(
            "the image size {width}x{height} is empty; --width and --height must be at least 1"
        )));
    }
    if !time.is_finite() {
        return Err(bad_input(
            "--time must be a number of seconds within float32's range (below 3.4e38 either way)",
        ));
    }
    Ok(())
}

impl ProfileOpts {
    pub fn check(&self) -> Result<()> {
        self.at.check()?;
        if self.frames == 0 {
            return Err(bad_input("--frames must be at least 1"));
        }
        at_most_timed("--frames", u64::from(self.frames))?;
        at_most_timed("--warmup", u64::from(self.warmup))?;
        if self.workgroup.is_empty() {
            return Err(bad_input("--workgroup needs at least one size"));
        }
        Ok(())
    }
}

impl SweepOpts {
    /// The knobs and their values, checked against the scene.
    pub fn knobs(&self, scene: &crate::scene::Scene) -> Result<Vec<(Knob, Vec<Value>)>> {
        self.at.check()?;
        if self.frames == 0 {
            return Err(bad_input("--frames must be at least 1"));
        }
        at_most_timed("--frames", u64::from(self.frames))?;
        if self.rounds == 0 {
            return Err(bad_input("--rounds must be at least 1"));
        }
        if self.max_rounds < self.rounds {
            return Err(bad_input(format!(
                "--max-rounds {} is below --rounds {}",
                self.max_rounds, self.rounds
            )));
        }
        let knobs = crate::profile::knob::choose(scene, &self.knobs, &self.values, &self.range)?;
        let cfg = self.config(knobs);
        let frames = crate::profile::sweep::timed_frames(&cfg);
        if frames > MAX_TIMED_FRAMES {
            return Err(bad_input(format!(
                "{} settings timed {} frames in each of up to {} rounds are {frames} frames, more \
                 than a measurement needs; at most {MAX_TIMED_FRAMES} in all (fewer values, \
                 --frames or --max-rounds)",
                crate::profile::sweep::row_count(&cfg),
                self.frames,
                self.max_rounds
            )));
        }
        Ok(cfg.knobs)
    }

    /// The sweep these options ask for, with these knobs.
    pub fn config(&self, knobs: Vec<(Knob, Vec<Value>)>) -> crate::profile::sweep::SweepConfig {
        crate::profile::sweep::SweepConfig {
            width: self.at.width,
            height: self.at.height,
            time: self.at.time,
            frames: self.frames,
            rounds: self.rounds,
            max_rounds: self.max_rounds,
            spread: crate::profile::sweep::SPREAD,
            knobs,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each command renders at its own default size (a generic options
    /// struct once gave every command render's 1280x720).
    #[test]
    fn each_command_has_its_own_default_size() {
        let at = |args: &[&str]| -> [u32; 2] {
            let opts = Opts::try_parse_from([&["marcher"], args].concat()).unwrap();
            let (w, h, t) = match opts.command {
                Command::Render(o) => (o.at.width, o.at.height, o.at.time),
                Command::Gallery(o) => (o.at.width, o.at.height, o.at.time),
                Command::Profile(o) => (o.at.width, o.at.height, o.at.time),
                Command::Sweep(o) => (o.at.width, o.at.height, o.at.time),
                Command::Tune(o) => (o.at.width, o.at.height, o.at.time),
                Command::Bench(o) => (o.at.width, o.at.height, o.at.time),
                Command::Check(o) => (o.at.width, o.at.height, o.at.time),
                c => panic!("{c:?} has no size"),
            };
            assert!(t == 1.0 || args.contains(&"--time"));
            [w, h]
        };
        assert_eq!(at(&["render"]), [1280, 720]);
        assert_eq!(at(&["gallery"]), [320, 180]);
        assert_eq!(at(&["profile"]), [640, 360]);
        assert_eq!(at(&["bench"]), [640, 360]);
        assert_eq!(at(&["sweep"]), [320, 180]);
        assert_eq!(at(&["check"]), [320, 180]);
        assert_eq!(at(&["check", "--width", "7", "--time", "2"]), [7, 180]);
        // The viewer starts where the others render.
        let Command::View(v) = Opts::try_parse_from(["marcher", "view"]).unwrap().command else {
            panic!("view")
        };
        assert_eq!(v.time, DEFAULT_TIME);
    }

    #[test]
    fn workgroups_parse_and_reject_nonsense() {
        assert_eq!(parse_workgroup("16x8"), Ok([16, 8]));
        assert_eq!(parse_workgroup("32X4"), Ok([32, 4]));
        assert!(parse_workgroup("0x8").is_err());
        assert!(parse_workgroup("16").is_err());
        assert!(parse_workgroup("ax8").is_err());
    }
}
