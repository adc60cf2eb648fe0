//! The accuracy-against-time study: a reference render with every knob at
//! its most accurate, then each knob swept over a range with the others at
//! the scene's own values, each setting timed per pass and compared with
//! the reference.

use crate::render::Params;
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::Result;
use serde::Serialize;

use super::metrics::{compare, ErrorMetrics};
use super::Stats;
use crate::render::{Frame, RenderDesc, Renderer};
use crate::scene::types::{Effect, Node, NormalEstimator, SceneFile, Shadows};
use crate::scene::Scene;
use crate::vulkan::Device;

/// A knob's value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    Number(f64),
    Normal(NormalEstimator),
    Shadow(u8), // 0 hard, 1 soft, 2 improved
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Number(v) => write!(f, "{v}"),
            Value::Normal(n) => write!(f, "{n:?}"),
            Value::Shadow(0) => f.write_str("Hard"),
            Value::Shadow(1) => f.write_str("Soft"),
            Value::Shadow(_) => f.write_str("Improved"),
        }
    }
}

/// The knobs, by the names `--knobs`, `--values` and `--range` take.
pub const KNOBS: &[&str] = &[
    "epsilon",
    "relative-epsilon",
    "steps",
    "distance",
    "normal",
    "normal-epsilon",
    "shadow-steps",
    "shadow-epsilon",
    "shadow-method",
    "bounces",
    "ao-samples",
    "aa-samples",
    "iterations",
];

/// Whether the knob is a whole number (ranges round to integers).
pub fn is_integer(knob: &str) -> bool {
    matches!(
        knob,
        "steps" | "shadow-steps" | "bounces" | "ao-samples" | "aa-samples" | "iterations"
    )
}

/// Whether a knob changes anything in this scene.
pub fn applies(knob: &str, scene: &Scene) -> bool {
    match knob {
        "shadow-steps" | "shadow-epsilon" | "shadow-method" => scene.has_effect("Shadows"),
        "bounces" => scene.has_effect("Reflections"),
        "ao-samples" => scene.has_effect("AmbientOcclusion"),
        "iterations" => fractal_iterations(&scene.file.root).is_some(),
        _ => true,
    }
}

/// The largest fractal iteration count in the tree, if it has a fractal.
fn fractal_iterations(node: &Node) -> Option<u32> {
    let mut best = None;
    node.walk(&mut |n| {
        if let Node::Menger { iterations, .. } | Node::Mandelbulb { iterations, .. } = n {
            best = Some(best.map_or(*iterations, |b: u32| b.max(*iterations)));
        }
    });
    best
}

/// The values swept when the user names none.
pub fn default_values(knob: &str, scene: &Scene) -> Vec<Value> {
    let n = |v: &[f64]| v.iter().map(|x| Value::Number(*x)).collect();
    match knob {
        "epsilon" => n(&[0.1, 0.03, 0.01, 0.003, 0.001, 0.0003, 0.0001]),
        "relative-epsilon" => n(&[8.0, 4.0, 2.0, 1.0, 0.5, 0.25]),
        "steps" => n(&[16.0, 32.0, 64.0, 100.0, 200.0, 400.0]),
        "distance" => n(&[10.0, 20.0, 40.0, 80.0]),
        "normal" => vec![
            Value::Normal(NormalEstimator::Forward),
            Value::Normal(NormalEstimator::Central),
            Value::Normal(NormalEstimator::Tetrahedral),
        ],
        "normal-epsilon" => n(&[0.03, 0.01, 0.003, 0.001, 0.0003, 0.0001]),
        "shadow-steps" => n(&[8.0, 16.0, 32.0, 64.0, 128.0]),
        "shadow-epsilon" => n(&[0.03, 0.01, 0.003, 0.001, 0.0003]),
        "shadow-method" => vec![Value::Shadow(0), Value::Shadow(1), Value::Shadow(2)],
        "bounces" => n(&[1.0, 2.0, 3.0, 4.0]),
        "ao-samples" => n(&[1.0, 2.0, 4.0, 8.0, 16.0]),
        "aa-samples" => n(&[1.0, 2.0, 4.0, 8.0, 16.0]),
        "iterations" => {
            let own = fractal_iterations(&scene.file.root).unwrap_or(1);
            (1..=own).map(|i| Value::Number(f64::from(i))).collect()
        }
        _ => vec![],
    }
}

fn set_effect(file: &mut SceneFile, effect: Effect) {
    let name = crate::scene::effect_name(&effect);
    file.effects
        .retain(|e| crate::scene::effect_name(e) != name);
    file.effects.push(effect);
}

fn set_iterations(node: &mut Node, value: u32) {
    node.walk_mut(&mut |n| {
        if let Node::Menger { iterations, .. } | Node::Mandelbulb { iterations, .. } = n {
            *iterations = value;
        }
    });
}

fn shadow_k(file: &SceneFile) -> f32 {
    file.effects
        .iter()
        .find_map(|e| match e {
            Effect::Shadows(Shadows::Soft { k } | Shadows::Improved { k }) => Some(*k),
            _ => None,
        })
        .unwrap_or(16.0)
}

/// The scene with one knob set.
pub fn apply(scene: &Scene, knob: &str, value: Value) -> Scene {
    let mut s = scene.clone();
    let f = &mut s.file;
    let num = match value {
        Value::Number(v) => v,
        _ => 0.0,
    };
    match (knob, value) {
        ("epsilon", _) => f.march.hit_epsilon = num as f32,
        ("relative-epsilon", _) => {
            // Relative alone: the absolute floor well below it.
            f.march.relative_epsilon = num as f32;
            f.march.hit_epsilon = 1e-6;
        }
        ("steps", _) => f.march.max_steps = num as u32,
        ("distance", _) => f.march.max_distance = num as f32,
        ("normal", Value::Normal(n)) => f.march.normal = n,
        ("normal-epsilon", _) => f.march.normal_epsilon = Some(num as f32),
        ("shadow-steps", _) => f.march.shadow_steps = num as u32,
        ("shadow-epsilon", _) => f.march.shadow_epsilon = Some(num as f32),
        ("shadow-method", Value::Shadow(m)) => {
            let k = shadow_k(f);
            let method = match m {
                0 => Shadows::Hard,
                1 => Shadows::Soft { k },
                _ => Shadows::Improved { k },
            };
            set_effect(f, Effect::Shadows(method));
        }
        ("bounces", _) => set_effect(
            f,
            Effect::Reflections {
                bounces: num as u32,
            },
        ),
        ("ao-samples", _) => {
            let (distance, strength) = f
                .effects
                .iter()
                .find_map(|e| match e {
                    Effect::AmbientOcclusion {
                        distance, strength, ..
                    } => Some((*distance, *strength)),
                    _ => None,
                })
                .unwrap_or((0.5, 1.0));
            set_effect(
                f,
                Effect::AmbientOcclusion {
                    samples: num as u32,
                    distance,
                    strength,
                },
            );
        }
        ("aa-samples", _) => set_effect(
            f,
            Effect::AntiAliasing {
                samples: num as u32,
            },
        ),
        ("iterations", _) => set_iterations(&mut f.root, num as u32),
        _ => {}
    }
    s
}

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
                bounces: (b + 2).min(8),
            },
        );
    }
    if scene.has_effect("AmbientOcclusion") {
        s = apply(&s, "ao-samples", Value::Number(32.0));
    }
    let samples = scene.samples().max(16);
    apply(&s, "aa-samples", Value::Number(f64::from(samples)))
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
    pub knobs: Vec<(String, Vec<Value>)>,
}

/// Renderers by the code they run, so that settings that only change
/// uniforms share one (and its compiled pipelines).
struct Renderers<'a> {
    device: &'a Arc<Device>,
    width: u32,
    height: u32,
    cache: HashMap<(String, u32, bool), Renderer>,
}

impl Renderers<'_> {
    fn get(&mut self, scene: &Scene, instrumented: bool) -> Result<&mut Renderer> {
        let key = (scene.generate().source, scene.samples(), instrumented);
        if !self.cache.contains_key(&key) {
            let desc = RenderDesc::for_scene_with(scene, self.width, self.height, instrumented)?;
            let r = Renderer::new(self.device, &desc)?;
            self.cache.insert(key.clone(), r);
        }
        Ok(self.cache.get_mut(&key).expect("inserted above"))
    }
}

/// What one setting measured.
struct Measured {
    /// The last timed frame, with the instrumented frame's depth.
    frame: Frame,
    /// Median GPU time per pass.
    passes: Vec<(String, f64)>,
    total_ms: Stats,
    evals_per_pixel: f64,
}

/// Renders a setting: one warm-up, `frames` timed frames, and one
/// instrumented frame (depth and evaluation counts).
fn measure(renderers: &mut Renderers<'_>, scene: &Scene, cfg: &SweepConfig) -> Result<Measured> {
    let params = Params::from_scene(scene, cfg.time, cfg.width, cfg.height);
    let r = renderers.get(scene, false)?;
    r.frame(&params)?;
    let mut totals = Vec::new();
    let mut per_pass: Vec<(String, Vec<f64>)> = Vec::new();
    let mut last = None;
    for _ in 0..cfg.frames.max(1) {
        let f = r.frame(&params)?;
        totals.push(f.gpu_ms.unwrap_or(0.0));
        for (i, p) in f.passes.iter().enumerate() {
            if per_pass.len() <= i {
                per_pass.push((p.name.to_string(), Vec::new()));
            }
            per_pass[i].1.push(p.ms);
        }
        last = Some(f);
    }
    let mut frame = last.expect("at least one frame");
    let counted = renderers.get(scene, true)?.frame(&params)?;
    frame.depth = counted.depth;
    let evals = counted.evals.unwrap_or_default();
    let mean = evals.iter().map(|&e| f64::from(e)).sum::<f64>() / evals.len().max(1) as f64;
    let passes = per_pass
        .into_iter()
        .map(|(n, v)| (n, Stats::of(&v).median))
        .collect();
    Ok(Measured {
        frame,
        passes,
        total_ms: Stats::of(&totals),
        evals_per_pixel: mean,
    })
}

/// Runs the study; `on_row` sees each row as it is done (for progress), and
/// the loop stops early, keeping the rows done, once `stop` is set.
pub fn sweep(
    device: &Arc<Device>,
    scene: &Scene,
    cfg: &SweepConfig,
    stop: &AtomicBool,
    on_row: &mut dyn FnMut(&Row),
) -> Result<Vec<Row>> {
    let mut renderers = Renderers {
        device,
        width: cfg.width,
        height: cfg.height,
        cache: HashMap::new(),
    };
    let reference_scene = reference(scene);
    let reference = measure(&mut renderers, &reference_scene, cfg)?;
    let mut rows = Vec::new();
    let mut push = |rows: &mut Vec<Row>, row: Row| {
        on_row(&row);
        rows.push(row);
    };
    push(
        &mut rows,
        Row {
            knob: "reference".into(),
            value: "most accurate".into(),
            passes: reference.passes.clone(),
            total_ms: reference.total_ms,
            error: compare(&reference.frame, &reference.frame),
            evals_per_pixel: reference.evals_per_pixel,
        },
    );
    let mut settings: Vec<(String, String, Scene)> =
        vec![("baseline".into(), "the scene's own".into(), scene.clone())];
    for (knob, values) in &cfg.knobs {
        for v in values {
            settings.push((knob.clone(), v.to_string(), apply(scene, knob, *v)));
        }
    }
    for (knob, value, s) in settings {
        if stop.load(Ordering::Relaxed) {
            break;
        }
        let m = measure(&mut renderers, &s, cfg)?;
        push(
            &mut rows,
            Row {
                knob,
                value,
                passes: m.passes,
                total_ms: m.total_ms,
                error: compare(&m.frame, &reference.frame),
                evals_per_pixel: m.evals_per_pixel,
            },
        );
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
