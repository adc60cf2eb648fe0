//! `marcher bench`: plain sphere tracing against the fast method on a set
//! of scenes, in interleaved rounds (plain, fast, plain, fast, ...) so that
//! the device's drift falls on both alike: per scene the median GPU time
//! per pass and in total, the distance evaluations per pixel, the error
//! against the sweep's reference render, and the ratios fast / plain.

use crate::render::FromScene;
use std::sync::Arc;

use anyhow::Result;
use serde::Serialize;

use super::metrics::{compare, ErrorMetrics};
use super::{counted_frame, mean_evals, sweep, Stats, Timings};
use crate::render::passes::pass;
use crate::render::{CompiledScene, Frame, Params, Renderer};
use crate::scene::types::Method;
use crate::scene::Scene;
use crate::vulkan::Device;

#[derive(Clone, Debug)]
pub struct BenchConfig {
    pub width: u32,
    pub height: u32,
    pub time: f32,
    /// Timed frames per method in each round.
    pub frames: u32,
    pub rounds: u32,
    pub workgroup: [u32; 2],
}

/// One method on one scene.
#[derive(Clone, Debug, Serialize)]
pub struct MethodRun {
    pub method: String,
    /// Median GPU ms per pass, over every timed frame of every round.
    pub passes: Vec<(String, f64)>,
    pub total_ms: Stats,
    pub evals_per_pixel: f64,
    pub error: ErrorMetrics,
}

/// Both methods on one scene, and fast / plain.
#[derive(Clone, Debug, Serialize)]
pub struct SceneBench {
    pub scene: String,
    pub plain: MethodRun,
    pub fast: MethodRun,
    pub time_ratio: f64,
    pub evals_ratio: f64,
    /// The time ratio fast would have were its marching free: its passes
    /// that march no ray (`Pass::marches_in`: the background, occlusion,
    /// and the composite where it marches no shadow ray), which no
    /// marching method changes, over plain's total.
    /// No speed-up of the marching takes the time ratio below it.
    pub time_ratio_floor: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct Bench {
    pub device: String,
    pub width: u32,
    pub height: u32,
    pub frames: u32,
    pub rounds: u32,
    pub scenes: Vec<SceneBench>,
}

fn with_method(scene: &Scene, method: Method) -> Scene {
    let mut s = scene.clone();
    s.file.march.method = method;
    s
}

/// One instrumented frame: evaluation counts and depth.
fn counted(device: &Arc<Device>, scene: &Scene, cfg: &BenchConfig) -> Result<Frame> {
    let params = Params::shutter(scene, cfg.time, None);
    counted_frame(
        device,
        scene,
        [cfg.width, cfg.height],
        cfg.workgroup,
        &params,
    )
}

/// Benchmarks one scene; `tick` is called after each timed batch.
pub fn bench_scene(
    device: &Arc<Device>,
    scene: &Scene,
    cfg: &BenchConfig,
    tick: &dyn Fn(),
) -> Result<SceneBench> {
    let reference = counted(device, &sweep::reference(scene), cfg)?;
    let methods = [Method::Plain, Method::Fast].map(|m| with_method(scene, m));
    let mut renderers = methods
        .iter()
        .map(|s| {
            Renderer::new(
                device,
                &CompiledScene::new(s)?,
                [cfg.width, cfg.height],
                cfg.workgroup,
            )
        })
        .collect::<Result<Vec<_>>>()?;
    let params: Vec<Vec<Params>> = methods
        .iter()
        .map(|s| Params::shutter(s, cfg.time, None))
        .collect();
    let mut timings = [Timings::default(), Timings::default()];
    for _ in 0..cfg.rounds {
        for m in 0..2 {
            timings[m].add(&mut renderers[m], &params[m], cfg.frames)?;
            tick();
        }
    }
    drop(renderers);
    let mut runs = Vec::new();
    for (m, s) in methods.iter().enumerate() {
        let f = counted(device, s, cfg)?;
        runs.push(MethodRun {
            method: format!("{:?}", s.file.march.method),
            passes: timings[m].passes(),
            total_ms: Stats::of(&timings[m].totals),
            evals_per_pixel: mean_evals(f.evals.as_deref().unwrap_or_default()),
            error: compare(&f, &reference),
        });
    }
    let fast = runs.pop().expect("two runs");
    let plain = runs.pop().expect("two runs");
    let unmarched: f64 = fast
        .passes
        .iter()
        .filter(|(name, _)| pass(name).is_some_and(|p| !p.marches_in(&methods[1])))
        .map(|(_, ms)| ms)
        .sum();
    Ok(SceneBench {
        scene: scene.path.display().to_string(),
        time_ratio: fast.total_ms.median / plain.total_ms.median,
        time_ratio_floor: unmarched / plain.total_ms.median,
        evals_ratio: fast.evals_per_pixel / plain.evals_per_pixel.max(1e-9),
        plain,
        fast,
    })
}

/// The bench as a markdown table.
pub fn table(b: &Bench) -> String {
    let mut s = format!(
        "{} scenes at {}x{} on {}, {} rounds of {} timed frames per method, interleaved\n\n",
        b.scenes.len(),
        b.width,
        b.height,
        b.device,
        b.rounds,
        b.frames
    );
    s.push_str(
        "(time floor: fast's passes that march no ray over plain's total, the time \
         ratio were fast's marching free)\n\n",
    );
    s.push_str(
        "| scene | method | total ms | passes (median ms) | evals/px | PSNR dB | hit/miss | time fast/plain | evals fast/plain | time floor |\n\
         |---|---|---:|---|---:|---:|---:|---:|---:|---:|\n",
    );
    for sc in &b.scenes {
        for (run, ratios) in [
            (&sc.plain, String::from(" | | |")),
            (
                &sc.fast,
                format!(
                    " | {:.2} | {:.2} | {:.2} |",
                    sc.time_ratio, sc.evals_ratio, sc.time_ratio_floor
                ),
            ),
        ] {
            let passes: Vec<String> = run
                .passes
                .iter()
                .map(|(n, ms)| format!("{n} {ms:.2}"))
                .collect();
            s.push_str(&format!(
                "| {} | {} | {:.2} | {} | {:.1} | {:.1} | {:.2}%{ratios}\n",
                std::path::Path::new(&sc.scene)
                    .file_stem()
                    .map_or(sc.scene.clone(), |f| f.to_string_lossy().into_owned()),
                run.method,
                run.total_ms.median,
                passes.join(", "),
                run.evals_per_pixel,
                run.error.psnr_db,
                100.0 * run.error.hit_miss,
            ));
        }
    }
    s
}
