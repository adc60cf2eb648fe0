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
use super::metrics::{compare, ErrorMetrics};
use super::{mean_evals, Stats, Timings};
use crate::render::{CodeKey, CompiledScene, Frame, Renderer};
use crate::scene::types::{Effect, EffectKind, NormalEstimator};
use crate::scene::Scene;
use crate::vulkan::Device;

/// Every knob at its most accurate: a tiny epsilon, many steps, a long
/// ray, central differences with a small offset, many shadow steps, and
/// 16 samples per pixel.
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

/// One row of the study.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    pub knob: String,
    pub value: String,
    /// Median GPU time per pass over the timed frames.
    pub passes: Vec<(String, f64)>,
    pub total_ms: Stats,
    pub error: ErrorMetrics,
    pub evals_per_pixel: f64,
}

pub struct SweepConfig {
    pub width: u32,
    pub height: u32,
    pub time: f32,
    pub frames: u32,
    /// (knob, values), in order.
    pub knobs: Vec<(Knob, Vec<Value>)>,
}

/// Renderers by the code they run, so that settings that only change
/// uniforms share one (and its compiled pipelines).
struct Renderers<'a> {
    device: &'a Arc<Device>,
    width: u32,
    height: u32,
    cache: HashMap<CodeKey, Renderer>,
}

impl Renderers<'_> {
    fn get(&mut self, scene: &Scene, instrumented: bool) -> Result<&mut Renderer> {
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
}

/// What one setting left against the reference, from its instrumented
/// frame and a plain one.
struct Accuracy {
    /// A plain frame, with the instrumented frame's depth.
    frame: Frame,
    evals_per_pixel: f64,
}

fn accuracy(renderers: &mut Renderers<'_>, scene: &Scene, cfg: &SweepConfig) -> Result<Accuracy> {
    let params = Params::from_scene(scene, cfg.time);
    let mut frame = renderers.get(scene, false)?.frame(&params)?;
    let counted = renderers.get(scene, true)?.frame(&params)?;
    frame.depth = counted.depth;
    Ok(Accuracy {
        frame,
        evals_per_pixel: mean_evals(counted.evals.as_deref().unwrap_or_default()),
    })
}

/// Rounds the timed frames are spread over: every setting is timed once
/// in each, in turn, so that the device's drift (and a cold start) falls
/// on all alike and identical settings read alike.
pub const ROUNDS: u32 = 3;

/// The frames each setting but the reference is timed in each round (its
/// `frames` rounded up to whole rounds).
pub fn frames_per_round(frames: u32) -> u32 {
    frames.div_ceil(ROUNDS)
}

/// Runs the study; `on_row` sees each row as it is done (for progress), and
/// the loop stops early, keeping the rows done, once `stop` is
/// not 0 (a signal's number). The
/// errors come first, one setting at a time; then the timing, `frames`
/// per setting (rounded up to a multiple of `ROUNDS`) spread over `ROUNDS`
/// interleaved rounds; the rows are done in the last round.
pub fn sweep(
    device: &Arc<Device>,
    scene: &Scene,
    cfg: &SweepConfig,
    stop: &AtomicUsize,
    on_row: &mut dyn FnMut(&Row),
) -> Result<Vec<Row>> {
    let mut renderers = Renderers {
        device,
        width: cfg.width,
        height: cfg.height,
        cache: HashMap::new(),
    };
    let mut settings: Vec<(String, String, Scene)> = vec![
        ("reference".into(), "most accurate".into(), reference(scene)),
        ("baseline".into(), "the scene's own".into(), scene.clone()),
    ];
    for (knob, values) in &cfg.knobs {
        for v in values {
            settings.push((
                knob.name().to_string(),
                v.to_string(),
                knob.apply(scene, *v),
            ));
        }
    }
    let mut measured = Vec::new();
    for (_, _, s) in &settings {
        if stop.load(Ordering::Relaxed) != 0 {
            return Ok(Vec::new());
        }
        measured.push(accuracy(&mut renderers, s, cfg)?);
    }
    let reference_frame = measured[0].frame.clone();
    let frames = cfg.frames.max(1);
    let mut timings: Vec<Timings> = settings.iter().map(|_| Timings::default()).collect();
    let mut rows = Vec::new();
    let row = |k: usize, t: &Timings| Row {
        knob: settings[k].0.clone(),
        value: settings[k].1.clone(),
        passes: t.passes(),
        total_ms: Stats::of(&t.totals),
        error: compare(&measured[k].frame, &reference_frame),
        evals_per_pixel: measured[k].evals_per_pixel,
    };
    // The reference (many times the work) is timed on its own: in the
    // rounds, the setting after it read a third faster than its equals.
    let time = |renderers: &mut Renderers<'_>, t: &mut Timings, s: &Scene, n: u32| {
        t.add(
            renderers.get(s, false)?,
            &Params::from_scene(s, cfg.time),
            n,
        )
    };
    time(&mut renderers, &mut timings[0], &settings[0].2, frames)?;
    let r = row(0, &timings[0]);
    on_row(&r);
    rows.push(r);
    for round in 0..ROUNDS {
        let n = frames_per_round(frames);
        for k in 1..settings.len() {
            if stop.load(Ordering::Relaxed) != 0 {
                return Ok(rows);
            }
            time(&mut renderers, &mut timings[k], &settings[k].2, n)?;
            if round + 1 == ROUNDS {
                let r = row(k, &timings[k]);
                on_row(&r);
                rows.push(r);
            }
        }
    }
    Ok(rows)
}

/// The number of rows a sweep makes (reference, baseline, settings).
pub fn row_count(cfg: &SweepConfig) -> usize {
    2 + cfg.knobs.iter().map(|(_, v)| v.len()).sum::<usize>()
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

pub fn csv(rows: &[Row]) -> String {
    let passes = pass_columns(rows);
    let mut s = String::from("knob,value,total_ms");
    for p in &passes {
        s.push_str(&format!(",{p}_ms"));
    }
    s.push_str(",psnr_db,mean_error,max_error,hit_miss,depth_error,evals_per_pixel\n");
    for r in rows {
        s.push_str(&format!("{},{},{:.4}", r.knob, r.value, r.total_ms.median));
        for p in &passes {
            match pass_ms(r, p) {
                Some(ms) => s.push_str(&format!(",{ms:.4}")),
                None => s.push(','),
            }
        }
        s.push_str(&format!(
            ",{:.3},{:.4},{:.2},{:.6},{:.6},{:.1}\n",
            r.error.psnr_db,
            r.error.mean_error,
            r.error.max_error,
            r.error.hit_miss,
            r.error.depth_error,
            r.evals_per_pixel
        ));
    }
    s
}

pub fn markdown(rows: &[Row], front: &[usize]) -> String {
    let passes = pass_columns(rows);
    let mut s = String::from("| knob | value | total ms |");
    for p in &passes {
        s.push_str(&format!(" {p} ms |"));
    }
    s.push_str(" PSNR dB | mean err | max err | hit/miss | depth err | evals/px | Pareto |\n|---|---|---:|");
    for _ in &passes {
        s.push_str("---:|");
    }
    s.push_str("---:|---:|---:|---:|---:|---:|:---:|\n");
    for (i, r) in rows.iter().enumerate() {
        s.push_str(&format!(
            "| {} | {} | {:.2} |",
            r.knob, r.value, r.total_ms.median
        ));
        for p in &passes {
            match pass_ms(r, p) {
                Some(ms) => s.push_str(&format!(" {ms:.2} |")),
                None => s.push_str(" |"),
            }
        }
        let psnr = if r.error.psnr_db.is_finite() {
            format!("{:.1}", r.error.psnr_db)
        } else {
            "∞".into()
        };
        s.push_str(&format!(
            " {psnr} | {:.3} | {:.1} | {:.2}% | {:.4} | {:.0} | {} |\n",
            r.error.mean_error,
            r.error.max_error,
            100.0 * r.error.hit_miss,
            r.error.depth_error,
            r.evals_per_pixel,
            if front.contains(&i) { "★" } else { "" }
        ));
    }
    s
}
