//! The accuracy-against-time study: a reference render with every knob at
//! its most accurate, then each knob swept over a range with the others at
//! the scene's own values, each setting timed per pass and compared with
//! the reference.

use crate::render::FromScene;
use crate::render::Params;
use std::collections::HashMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use anyhow::Result;
use serde::Serialize;

use super::knob::set_effect;
pub use super::knob::{Kind, Knob, Value};
use super::metrics::{compare, compare_with_map, heatmap, ErrorMetrics};
use super::{mean_evals, Ratio, Stats, Timings};
use crate::render::{CodeKey, CompiledScene, Frame, Renderer};
use crate::scene::types::{Effect, EffectKind, NormalEstimator};
use crate::scene::Scene;
use crate::vulkan::Device;

/// Every knob at its most accurate: a tiny epsilon, many steps, a long
/// ray, central differences with a small offset, many shadow steps, two
/// more bounces, 32 occlusion samples and 16 samples per pixel. Two knobs
/// keep other values than their own references: the march method stays
/// the scene's (the fast method, unless it says otherwise: its frames are
/// plain sphere tracing's within FLIP 0.003 on the seed, at a third of the
/// work, and the reference is the sweep's dearest frame), and the epsilon
/// is absolute (1e-5; the relative epsilon's own reference is 0.125 of a
/// pixel).
pub fn reference(scene: &Scene) -> Scene {
    let mut s = scene.clone();
    let f = &mut s.file;
    f.march.hit_epsilon = 1e-5;
    f.march.relative_epsilon = 0.0;
    f.march.max_steps = 4000;
    f.march.max_distance *= 4.0;
    f.march.normal = NormalEstimator::Central;
    f.march.normal_epsilon = Some(1e-4);
    f.march.shadow_steps = 1024;
    f.march.shadow_epsilon = Some(1e-5);
    let bounces = f.effects.iter().find_map(|e| match e {
        Effect::Reflections { bounces } => Some(*bounces),
        _ => None,
    });
    if let Some(b) = bounces {
        set_effect(
            f,
            Effect::Reflections {
                bounces: (b + 2).min(crate::interface::limits::MAX_BOUNCES),
            },
        );
    }
    if scene.has_effect(EffectKind::AmbientOcclusion) {
        s = Knob::AoSamples.apply(&s, Value::Number(32.0));
    }
    let samples = scene.samples().max(16);
    Knob::AaSamples.apply(&s, Value::Number(f64::from(samples)))
}

/// One row of the study: a setting, its time and work, and the error it
/// leaves against two references.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    pub knob: String,
    pub value: String,
    /// Median GPU time per pass over the timed frames.
    pub passes: Vec<(String, f64)>,
    pub total_ms: Stats,
    /// The time as a ratio to the baseline's in the same rounds, with its
    /// interval. The baseline's own row: its second timing in each round
    /// against its first (what timing one setting twice gives); the
    /// reference's: timed apart, without an interval.
    pub time: Ratio,
    pub evals_per_pixel: f64,
    /// The knob's own reference (`steps=4000`): the scene with only this
    /// knob at its most accurate value. None for the reference and the
    /// baseline.
    pub knob_reference: Option<String>,
    /// The error against the knob's own reference: this knob's share alone.
    pub vs_knob: Option<ErrorMetrics>,
    /// The error against the all-knobs reference (every knob at its most
    /// accurate at once).
    pub vs_all: ErrorMetrics,
    /// FLIP's map as colours (RGBA at the sweep's size): against the knob's
    /// own reference for a knob's rows, against the all-knobs reference for
    /// the baseline and the reference.
    #[serde(skip)]
    pub heatmap: Vec<u8>,
}

pub struct SweepConfig {
    pub width: u32,
    pub height: u32,
    pub time: f32,
    /// Timed frames per setting in each round (the fastest is its time
    /// there).
    pub frames: u32,
    /// The rounds every setting is timed in.
    pub rounds: u32,
    /// The rounds a setting may be timed in at most: while its interval is
    /// wider than `spread`, it is timed in one more round.
    pub max_rounds: u32,
    /// Half the interval's width, relative to the ratio, above which a
    /// setting gets another round.
    pub spread: f64,
    /// (knob, values), in order.
    pub knobs: Vec<(Knob, Vec<Value>)>,
}

/// What a sweep found.
pub struct Sweep {
    pub rows: Vec<Row>,
    pub width: u32,
    pub height: u32,
    /// The all-knobs reference's and the baseline's pictures (RGBA).
    pub reference: Vec<u8>,
    pub baseline: Vec<u8>,
    /// The baseline against each knob's own reference: where the scene's
    /// own value of that knob stands on its curve.
    pub baseline_vs_knob: Vec<(String, ErrorMetrics)>,
    /// The most rounds any setting was timed in.
    pub rounds: u32,
}

/// Progress, for the bar and the log.
pub enum Progress<'a> {
    /// A setting's error is measured (the first phase, one per row).
    Measured(&'a Row),
    /// A round of timing is done: its number, and the settings it timed.
    Round { round: u32, settings: usize },
}

/// Renderers by the code they run, so that settings that only change
/// uniforms share one (and its compiled pipelines).
pub(super) struct Renderers<'a> {
    pub device: &'a Arc<Device>,
    pub width: u32,
    pub height: u32,
    pub cache: HashMap<CodeKey, Renderer>,
}

impl Renderers<'_> {
    pub(super) fn get(&mut self, scene: &Scene, instrumented: bool) -> Result<&mut Renderer> {
        let key = CodeKey::of(scene, instrumented);
        if !self.cache.contains_key(&key) {
            let compiled = CompiledScene::with(scene, instrumented)?;
            let r = Renderer::new(
                self.device,
                &compiled,
                [self.width, self.height],
                crate::render::DEFAULT_WORKGROUP,
            )?;
            self.cache.insert(key.clone(), r);
        }
        Ok(self.cache.get_mut(&key).expect("inserted above"))
    }

    /// A plain frame, with an instrumented frame's depth, and the
    /// evaluations per pixel that one counted.
    pub(super) fn measure(&mut self, scene: &Scene, time: f32) -> Result<(Frame, f64)> {
        let params = Params::shutter(scene, time, None);
        let mut frame = self.get(scene, false)?.frame_at(&params)?;
        let counted = self.get(scene, true)?.frame_at(&params)?;
        frame.depth = counted.depth;
        Ok((
            frame,
            mean_evals(counted.evals.as_deref().unwrap_or_default()),
        ))
    }

    /// `frames` timed frames of `scene` added to `t`; the fastest of them.
    /// Lavapipe's noise only ever adds time (a thread that wakes late, a
    /// neighbour's work), so the fastest frame of a few is the stable one.
    pub(super) fn time(
        &mut self,
        t: &mut Timings,
        scene: &Scene,
        time: f32,
        frames: u32,
    ) -> Result<f64> {
        let before = t.totals.len();
        t.add(
            self.get(scene, false)?,
            &Params::shutter(scene, time, None),
            frames,
        )?;
        Ok(Stats::of(&t.totals[before..]).min)
    }
}

/// One setting of the study.
struct Setting {
    knob: String,
    value: String,
    scene: Scene,
}

/// The share of the interval above which a setting is timed again.
pub const SPREAD: f64 = 0.05;

/// Runs the study; `progress` hears of each row measured and each round
/// timed, and the work stops early, keeping what is done, once `stop` is
/// not 0 (a signal's number). First each setting's error, against the
/// all-knobs reference and its knob's own (rendered once per knob); then
/// the reference timed apart (many times the work, it slowed what came
/// after it in the rounds); then the rounds: the baseline timed at each
/// round's start and end, every setting between, each setting's time in a
/// round divided by the mean of that round's two baselines. After
/// `rounds`, only the settings whose interval is wider than `spread` are
/// timed again, up to `max_rounds`.
pub fn sweep(
    device: &Arc<Device>,
    scene: &Scene,
    cfg: &SweepConfig,
    stop: &AtomicUsize,
    progress: &mut dyn FnMut(Progress<'_>),
) -> Result<Sweep> {
    let stopped = || stop.load(Ordering::Relaxed) != 0;
    let mut renderers = Renderers {
        device,
        width: cfg.width,
        height: cfg.height,
        cache: HashMap::new(),
    };
    let mut settings = vec![
        Setting {
            knob: "reference".into(),
            value: "most accurate".into(),
            scene: reference(scene),
        },
        Setting {
            knob: "baseline".into(),
            value: "the scene's own".into(),
            scene: scene.clone(),
        },
    ];
    let (reference_frame, reference_evals) = renderers.measure(&settings[0].scene, cfg.time)?;
    let (baseline_frame, baseline_evals) = renderers.measure(scene, cfg.time)?;
    let untimed = |s: &Setting, evals: f64, vs_all: ErrorMetrics, heatmap: Vec<u8>| Row {
        knob: s.knob.clone(),
        value: s.value.clone(),
        passes: Vec::new(),
        total_ms: Stats::of(&[]),
        time: Ratio::of(&[]),
        evals_per_pixel: evals,
        knob_reference: None,
        vs_knob: None,
        vs_all,
        heatmap,
    };
    let (w, h) = (cfg.width, cfg.height);
    let mut rows = vec![untimed(
        &settings[0],
        reference_evals,
        compare(&reference_frame, &reference_frame),
        heatmap(&vec![0.0; (w * h) as usize], w, h),
    )];
    progress(Progress::Measured(&rows[0]));
    let (vs_all, map) = compare_with_map(&baseline_frame, &reference_frame);
    rows.push(untimed(
        &settings[1],
        baseline_evals,
        vs_all,
        heatmap(&map, w, h),
    ));
    progress(Progress::Measured(&rows[1]));
    let mut baseline_vs_knob = Vec::new();
    let done = |rows: Vec<Row>, baseline_vs_knob, rounds| Sweep {
        rows,
        width: w,
        height: h,
        reference: reference_frame.rgba.clone(),
        baseline: baseline_frame.rgba.clone(),
        baseline_vs_knob,
        rounds,
    };

    for (knob, values) in &cfg.knobs {
        if stopped() {
            return Ok(done(rows, baseline_vs_knob, 0));
        }
        let accurate = knob.accurate(scene);
        let own = format!("{}={accurate}", knob.name());
        let (own_frame, _) = renderers.measure(&knob.apply(scene, accurate), cfg.time)?;
        baseline_vs_knob.push((
            knob.name().to_string(),
            compare(&baseline_frame, &own_frame),
        ));
        for v in values {
            if stopped() {
                return Ok(done(rows, baseline_vs_knob, 0));
            }
            let setting = Setting {
                knob: knob.name().to_string(),
                value: v.to_string(),
                scene: knob.apply(scene, *v),
            };
            let (frame, evals) = renderers.measure(&setting.scene, cfg.time)?;
            let (vs_knob, map) = compare_with_map(&frame, &own_frame);
            let mut row = untimed(
                &setting,
                evals,
                compare(&frame, &reference_frame),
                heatmap(&map, w, h),
            );
            row.knob_reference = Some(own.clone());
            row.vs_knob = Some(vs_knob);
            progress(Progress::Measured(&row));
            rows.push(row);
            settings.push(setting);
        }
    }

    // The timing.
    let frames = cfg.frames.max(1);
    let mut timings: Vec<Timings> = settings.iter().map(|_| Timings::default()).collect();
    let mut ratios: Vec<Vec<f64>> = vec![Vec::new(); settings.len()];
    if stopped() {
        return Ok(done(rows, baseline_vs_knob, 0));
    }
    // The fastest of as many frames as a round gives each setting, set
    // against the median of the baseline's rounds, each the fastest of as
    // many: the fastest of more frames would read faster by that alone.
    let reference_ms = renderers.time(&mut timings[0], &settings[0].scene, cfg.time, frames)?;
    let mut baseline_rounds = Vec::new();
    let mut rounds = 0;
    'rounds: for round in 0..cfg.max_rounds.max(cfg.rounds) {
        let active: Vec<usize> = (2..settings.len())
            .filter(|&k| round < cfg.rounds || Ratio::of(&ratios[k]).spread() > cfg.spread)
            .collect();
        if active.is_empty() && round >= cfg.rounds {
            break;
        }
        let mut this_round = Vec::new();
        // The baseline with the same frames as every setting: the fastest
        // of more frames would read faster by that alone.
        let first = renderers.time(&mut timings[1], scene, cfg.time, frames)?;
        baseline_rounds.push(first);
        for &k in &active {
            if stopped() {
                break 'rounds;
            }
            let ms = renderers.time(&mut timings[k], &settings[k].scene, cfg.time, frames)?;
            this_round.push((k, ms));
        }
        if stopped() {
            break;
        }
        let last = renderers.time(&mut timings[1], scene, cfg.time, frames)?;
        let base = 0.5 * (first + last);
        ratios[1].push(last / first);
        for (k, ms) in this_round {
            ratios[k].push(ms / base);
        }
        rounds = round + 1;
        progress(Progress::Round {
            round: rounds,
            settings: active.len(),
        });
    }
    for (k, row) in rows.iter_mut().enumerate() {
        let t = &timings[k];
        if t.totals.is_empty() {
            continue;
        }
        row.passes = t.passes();
        row.total_ms = Stats::of(&t.totals);
        row.time = if k == 0 {
            // No round done (stopped first): no baseline to divide by.
            match Stats::of(&baseline_rounds).median {
                b if b > 0.0 => Ratio::apart(reference_ms / b),
                _ => Ratio::of(&[]),
            }
        } else {
            Ratio::of(&ratios[k])
        };
    }
    Ok(done(rows, baseline_vs_knob, rounds))
}

/// The number of rows a sweep makes (reference, baseline, settings).
pub fn row_count(cfg: &SweepConfig) -> usize {
    2 + cfg.knobs.iter().map(|(_, v)| v.len()).sum::<usize>()
}

/// The most frames a sweep times: every setting in every round, and the
/// baseline twice a round.
pub fn timed_frames(cfg: &SweepConfig) -> u64 {
    let rounds = u64::from(cfg.max_rounds.max(cfg.rounds));
    (row_count(cfg) as u64 + 1) * rounds * u64::from(cfg.frames)
}

/// Every pass that appears in any row, in first-seen order.
fn pass_columns(rows: &[Row]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for r in rows {
        for (n, _) in &r.passes {
            if !names.contains(n) {
                names.push(n.clone());
            }
        }
    }
    names
}

fn pass_ms(row: &Row, name: &str) -> Option<f64> {
    row.passes
        .iter()
        .find(|(n, _)| n == name)
        .map(|(_, ms)| *ms)
}

/// The error columns, in the CSV's order, with a prefix naming the
/// reference they are against.
fn error_header(prefix: &str) -> String {
    [
        "flip",
        "psnr_db",
        "mean_error",
        "max_error",
        "hit_miss",
        "depth_error",
    ]
    .map(|c| format!(",{prefix}_{c}"))
    .concat()
}

fn error_cells(e: Option<&ErrorMetrics>) -> String {
    match e {
        Some(e) => format!(
            ",{:.5},{:.3},{:.4},{:.2},{:.6},{:.6}",
            e.flip, e.psnr_db, e.mean_error, e.max_error, e.hit_miss, e.depth_error
        ),
        None => ",,,,,,".into(),
    }
}

/// Every row: the setting, its time (median ms, and its ratio to the
/// baseline with the interval), each pass's time, its work, and its error
/// against the knob's own reference (`knob_ref_*`) and against the
/// all-knobs reference (`all_ref_*`). Cells that do not apply are empty.
pub fn csv(rows: &[Row]) -> String {
    let passes = pass_columns(rows);
    let mut s = String::from(
        "knob,value,knob_reference,total_ms,time_ratio,time_ratio_low,time_ratio_high,rounds,within_noise",
    );
    for p in &passes {
        s.push_str(&format!(",{p}_ms"));
    }
    s.push_str(",evals_per_pixel");
    s.push_str(&error_header("knob_ref"));
    s.push_str(&error_header("all_ref"));
    s.push('\n');
    for r in rows {
        s.push_str(&format!(
            "{},{},{},",
            r.knob,
            r.value,
            r.knob_reference.as_deref().unwrap_or("")
        ));
        if r.total_ms.max > 0.0 {
            s.push_str(&format!("{:.4}", r.total_ms.median));
        }
        let t = &r.time;
        if t.median.is_finite() {
            s.push_str(&format!(",{:.4},", t.median));
            if t.rounds > 0 {
                s.push_str(&format!(
                    "{:.4},{:.4},{},{}",
                    t.low,
                    t.high,
                    t.rounds,
                    t.within_noise()
                ));
            } else {
                s.push_str(",,0,");
            }
        } else {
            s.push_str(",,,,,");
        }
        for p in &passes {
            match pass_ms(r, p) {
                Some(ms) => s.push_str(&format!(",{ms:.4}")),
                None => s.push(','),
            }
        }
        s.push_str(&format!(",{:.1}", r.evals_per_pixel));
        s.push_str(&error_cells(r.vs_knob.as_ref()));
        s.push_str(&error_cells(Some(&r.vs_all)));
        s.push('\n');
    }
    s
}

/// The time cell of a table: the ratio, its interval, and whether it is
/// within noise.
pub fn time_cell(t: &Ratio) -> String {
    if !t.median.is_finite() {
        "not timed".into()
    } else if t.rounds == 0 {
        format!("{:.2} (timed apart)", t.median)
    } else {
        format!(
            "{:.2} [{:.2}, {:.2}]{}",
            t.median,
            t.low,
            t.high,
            if t.within_noise() {
                " within noise"
            } else {
                ""
            }
        )
    }
}

/// The table: a row a setting; FLIP against the knob's own reference and
/// against the all-knobs one side by side, and the Pareto front (`front`,
/// indices into `rows`) against the all-knobs one.
pub fn markdown(rows: &[Row], front: &[usize]) -> String {
    let confidence = rows
        .iter()
        .filter(|r| r.time.rounds > 1)
        .map(|r| r.time.confidence)
        .fold(f64::INFINITY, f64::min);
    let mut s = format!(
        "Time: the ratio to the baseline timed in the same rounds, the median of the rounds' ratios \
         and an interval covering it with at least {:.0}% confidence; *within noise*: the interval \
         holds 1. FLIP: the mean of NVIDIA's FLIP, 0 for the same picture (at {} pixels per degree). \
         *Own reference*: the scene with only that knob at its most accurate; *all-knobs \
         reference*: every knob at once.\n\n",
        100.0 * if confidence.is_finite() { confidence.min(super::CONFIDENCE) } else { super::CONFIDENCE },
        super::metrics::PIXELS_PER_DEGREE
    );
    s.push_str(
        "| knob | value | time × baseline [interval] | median ms | evals/px | FLIP vs own reference | \
         own reference | FLIP vs all-knobs reference | PSNR dB vs all-knobs | hit/miss vs all-knobs | Pareto |\n\
         |---|---|---|---:|---:|---:|---|---:|---:|---:|:---:|\n",
    );
    for (i, r) in rows.iter().enumerate() {
        let psnr = if r.vs_all.psnr_db.is_finite() {
            format!("{:.1}", r.vs_all.psnr_db)
        } else {
            "∞".into()
        };
        s.push_str(&format!(
            "| {} | {} | {} | {} | {:.0} | {} | {} | {:.4} | {psnr} | {:.2}% | {} |\n",
            r.knob,
            r.value,
            time_cell(&r.time),
            if r.total_ms.max > 0.0 {
                format!("{:.2}", r.total_ms.median)
            } else {
                String::new()
            },
            r.evals_per_pixel,
            r.vs_knob
                .map(|e| format!("{:.4}", e.flip))
                .unwrap_or_default(),
            r.knob_reference.as_deref().unwrap_or(""),
            r.vs_all.flip,
            100.0 * r.vs_all.hit_miss,
            if front.contains(&i) { "★" } else { "" }
        ));
    }
    s
}
