//! Measuring: per-pass GPU time over many frames (`profile`), and what
//! each accuracy setting costs in time and leaves in error (`sweep`).

pub mod bench;
pub mod knob;
pub mod metrics;
pub mod plot;
pub mod report;
pub mod sweep;
pub mod tune;

use crate::render::FromScene;
use crate::render::Params;
use std::sync::Arc;

use anyhow::Result;
use serde::Serialize;

use crate::render::{CompiledScene, Frame, Renderer};
use crate::scene::Scene;
use crate::vulkan::Device;

/// Minimum, median and maximum of a set of timings, in milliseconds.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Stats {
    pub min: f64,
    pub median: f64,
    pub max: f64,
}

impl Stats {
    pub fn of(values: &[f64]) -> Self {
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let median = if n == 0 {
            0.0
        } else if n % 2 == 1 {
            v[n / 2]
        } else {
            0.5 * (v[n / 2 - 1] + v[n / 2])
        };
        Self {
            min: v.first().copied().unwrap_or(0.0),
            median,
            max: v.last().copied().unwrap_or(0.0),
        }
    }
}

/// The confidence `Ratio`'s interval is chosen for.
pub const CONFIDENCE: f64 = 0.9;

/// A setting's time as a ratio to the baseline's in the same rounds: the
/// median of the per-round ratios and a distribution-free confidence
/// interval for it (order statistics of the rounds' ratios: the narrowest
/// pair, `k`-th from each end, that still covers the median with at least
/// `CONFIDENCE`, whatever the distribution of the noise; from 5 rounds
/// on, so with fewer it is the rounds' whole range at less confidence).
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Ratio {
    pub median: f64,
    pub low: f64,
    pub high: f64,
    /// The rounds it is made of.
    pub rounds: u32,
    /// The probability that the interval covers the true median.
    pub confidence: f64,
}

impl Ratio {
    pub fn of(ratios: &[f64]) -> Self {
        let mut v: Vec<f64> = ratios.iter().copied().filter(|r| r.is_finite()).collect();
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let median = Stats::of(&v).median;
        if n == 0 {
            return Self {
                median: f64::NAN,
                low: f64::NAN,
                high: f64::NAN,
                rounds: 0,
                confidence: 0.0,
            };
        }
        // P(X_(k) <= median <= X_(n+1-k)) = P(k <= B <= n-k), B ~ Bin(n, 1/2),
        // its terms taken through logarithms (2^n overflows past 1023 rounds).
        let pmf: Vec<f64> = {
            let mut ln = -(n as f64) * std::f64::consts::LN_2;
            let mut p = Vec::with_capacity(n + 1);
            for i in 0..=n {
                p.push(ln.exp());
                ln += ((n - i) as f64 / (i + 1) as f64).ln();
            }
            p
        };
        let coverage = |k: usize| -> f64 { pmf[k..=n - k].iter().sum::<f64>() };
        let mut k = 1;
        while k < n / 2 && coverage(k + 1) >= CONFIDENCE {
            k += 1;
        }
        Self {
            median,
            low: v[k - 1],
            high: v[n - k],
            rounds: n as u32,
            confidence: if n >= 2 { coverage(k) } else { 0.0 },
        }
    }

    /// A ratio measured apart from the rounds: no interval.
    pub fn apart(median: f64) -> Self {
        Self {
            median,
            low: median,
            high: median,
            rounds: 0,
            confidence: 0.0,
        }
    }

    /// Whether the interval holds the baseline's ratio, 1: the difference
    /// from the baseline is not told apart from the noise.
    pub fn within_noise(&self) -> bool {
        self.rounds > 0 && self.low <= 1.0 && 1.0 <= self.high
    }

    /// Half the interval's width, relative to the median.
    pub fn spread(&self) -> f64 {
        if self.rounds == 0 {
            return 0.0;
        }
        0.5 * (self.high - self.low) / self.median
    }
}

/// A renderer's timed frames so far (`sweep` and `bench` add to them in
/// interleaved rounds): totals and each pass's times.
#[derive(Default)]
pub(crate) struct Timings {
    pub totals: Vec<f64>,
    pub per_pass: Vec<(String, Vec<f64>)>,
}

impl Timings {
    /// One untimed frame (what the setting before left behind settles),
    /// then `frames` timed ones. The device writes timestamps (the
    /// commands check it first).
    pub fn add(&mut self, r: &mut Renderer, params: &[Params], frames: u32) -> Result<()> {
        r.frame_at(params)?;
        for _ in 0..frames {
            let f = r.frame_at(params)?;
            self.totals.push(f.gpu_ms.unwrap_or(0.0));
            for (i, p) in f.passes.iter().enumerate() {
                if self.per_pass.len() <= i {
                    self.per_pass.push((p.name.to_string(), Vec::new()));
                }
                self.per_pass[i].1.push(p.ms);
            }
        }
        Ok(())
    }

    /// The median time of each pass.
    pub fn passes(&self) -> Vec<(String, f64)> {
        self.per_pass
            .iter()
            .map(|(n, v)| (n.clone(), Stats::of(v).median))
            .collect()
    }
}

/// One frame from an instrumented renderer: evaluation counts and depth.
pub(crate) fn counted_frame(
    device: &Arc<Device>,
    scene: &Scene,
    size: [u32; 2],
    workgroup: [u32; 2],
    params: &[Params],
) -> Result<Frame> {
    Renderer::new(device, &CompiledScene::with(scene, true)?, size, workgroup)?.frame_at(params)
}

/// The mean of per-pixel evaluation counts.
pub(crate) fn mean_evals(evals: &[u32]) -> f64 {
    evals.iter().map(|&e| f64::from(e)).sum::<f64>() / evals.len().max(1) as f64
}

#[derive(Clone, Debug, Serialize)]
pub struct PassStats {
    pub name: &'static str,
    pub ms: Stats,
}

/// One profile of a scene at one size and workgroup.
#[derive(Clone, Debug, Serialize)]
pub struct Profile {
    pub scene: String,
    pub device: String,
    pub width: u32,
    pub height: u32,
    pub workgroup: [u32; 2],
    pub frames: u32,
    pub samples_per_pixel: u32,
    pub passes: Vec<PassStats>,
    pub total_ms: Stats,
    /// Camera rays (pixels times samples) per second, at the median time.
    pub primary_rays_per_second: f64,
    /// Distance evaluations per pixel, all passes together, from one extra
    /// frame rendered with the counter compiled in.
    pub evals_per_pixel_mean: f64,
    pub evals_per_pixel_p99: f64,
    /// Shares of pixels whose ray ran out of steps: shown as background,
    /// and (next to a surface) shaded as hits; and of non-finite pixels.
    pub exhausted_miss_share: f64,
    pub exhausted_hit_share: f64,
    /// Share of pixels with a shadow ray out of steps (its light guessed).
    pub exhausted_shadow_share: f64,
    pub nonfinite_share: f64,
}

#[derive(Clone, Debug)]
pub struct ProfileConfig {
    pub width: u32,
    pub height: u32,
    pub time: f32,
    pub frames: u32,
    pub warmup: u32,
    pub workgroup: [u32; 2],
}

/// Renders `warmup` frames, then `frames` timed ones, then one counted.
pub fn profile(device: &Arc<Device>, scene: &Scene, cfg: &ProfileConfig) -> Result<Profile> {
    let (w, h) = (cfg.width, cfg.height);
    let params = Params::shutter(scene, cfg.time, None);
    let mut renderer = Renderer::new(device, &CompiledScene::new(scene)?, [w, h], cfg.workgroup)?;
    for _ in 0..cfg.warmup {
        renderer.frame_at(&params)?;
    }
    let names = renderer.pass_names();
    let mut per_pass: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    let mut totals = Vec::new();
    for _ in 0..cfg.frames {
        let f = renderer.frame_at(&params)?;
        let Some(total) = f.gpu_ms else {
            anyhow::bail!(
                "{} cannot write timestamps on its compute queue, so it cannot be profiled",
                device.adapter.name
            );
        };
        totals.push(total);
        for (i, p) in f.passes.iter().enumerate() {
            per_pass[i].push(p.ms);
        }
    }
    drop(renderer);

    let counted = counted_frame(device, scene, [w, h], cfg.workgroup, &params)?;
    let mut evals: Vec<u32> = counted.evals.unwrap_or_default();
    evals.sort_unstable();
    let mean = mean_evals(&evals);
    let p99 = evals
        .get(((evals.len() as f64) * 0.99) as usize)
        .copied()
        .unwrap_or(0);

    let total_ms = Stats::of(&totals);
    let rays = f64::from(w) * f64::from(h) * f64::from(scene.samples());
    let pixels = f64::from(w) * f64::from(h) * scene.tally_times() as f64;
    let share = |n: u32| f64::from(n) / pixels;
    Ok(Profile {
        scene: scene.path.display().to_string(),
        device: device.adapter.name.clone(),
        width: w,
        height: h,
        workgroup: cfg.workgroup,
        frames: cfg.frames,
        samples_per_pixel: scene.samples(),
        passes: names
            .iter()
            .zip(&per_pass)
            .map(|(name, v)| PassStats {
                name,
                ms: Stats::of(v),
            })
            .collect(),
        total_ms,
        primary_rays_per_second: rays / (total_ms.median / 1e3).max(1e-12),
        evals_per_pixel_mean: mean,
        evals_per_pixel_p99: f64::from(p99),
        exhausted_miss_share: share(counted.tally.exhausted_misses),
        exhausted_shadow_share: share(counted.tally.exhausted_shadows),
        exhausted_hit_share: share(counted.tally.exhausted_hits),
        nonfinite_share: share(counted.tally.nonfinite_pixels),
    })
}

/// The profile as a table for a terminal.
pub fn table(p: &Profile) -> String {
    let mut s = format!(
        "{} at {}x{} ({} sample{} per pixel), workgroup {}x{}, {} frames, on {}\n",
        p.scene,
        p.width,
        p.height,
        p.samples_per_pixel,
        if p.samples_per_pixel == 1 { "" } else { "s" },
        p.workgroup[0],
        p.workgroup[1],
        p.frames,
        p.device
    );
    s.push_str(&format!(
        "{:<12} {:>10} {:>10} {:>10}\n",
        "pass", "min ms", "median ms", "max ms"
    ));
    for pass in &p.passes {
        s.push_str(&format!(
            "{:<12} {:>10.3} {:>10.3} {:>10.3}\n",
            pass.name, pass.ms.min, pass.ms.median, pass.ms.max
        ));
    }
    s.push_str(&format!(
        "{:<12} {:>10.3} {:>10.3} {:>10.3}\n",
        "total", p.total_ms.min, p.total_ms.median, p.total_ms.max
    ));
    s.push_str(&format!(
        "primary rays per second: {:.3} M; distance evaluations per pixel: mean {:.1}, p99 {:.0}\n",
        p.primary_rays_per_second / 1e6,
        p.evals_per_pixel_mean,
        p.evals_per_pixel_p99
    ));
    s.push_str(&format!(
        "rays out of steps: {:.2}% of pixels shown as background, {:.2}% next to a surface shaded as hits, {:.2}% with a shadow ray's light guessed; NaN or infinite: {:.2}%\n",
        100.0 * p.exhausted_miss_share,
        100.0 * p.exhausted_hit_share,
        100.0 * p.exhausted_shadow_share,
        100.0 * p.nonfinite_share
    ));
    s
}

/// The scene as written and without the effects `left_out`, side by side:
/// each pass's median time (the median over interleaved rounds of each
/// round's median), the difference, the evaluations per pixel, and the
/// frame's time with the effects as a ratio to the frame without them (the
/// median of the rounds' ratios, with their range).
pub fn without_table(
    rounds: &[(Profile, Profile)],
    left_out: &[crate::scene::types::EffectKind],
) -> String {
    let (with, without) = &rounds[0];
    let names: Vec<&str> = left_out.iter().map(|e| e.name()).collect();
    let mut s = format!(
        "{} at {}x{}, with and without {} ({} interleaved rounds of {} frames each), \
         workgroup {}x{}, on {}\n",
        with.scene,
        with.width,
        with.height,
        names.join(", "),
        rounds.len(),
        with.frames,
        with.workgroup[0],
        with.workgroup[1],
        with.device
    );
    let median = |v: Vec<f64>| Stats::of(&v).median;
    let pass_ms = |pick: &dyn Fn(&(Profile, Profile)) -> &Profile, name: &str| -> Option<f64> {
        let v: Vec<f64> = rounds
            .iter()
            .filter_map(|r| {
                pick(r)
                    .passes
                    .iter()
                    .find(|p| p.name == name)
                    .map(|p| p.ms.median)
            })
            .collect();
        (!v.is_empty()).then(|| median(v))
    };
    s.push_str(&format!(
        "{:<12} {:>10} {:>12} {:>12}\n",
        "pass", "with ms", "without ms", "difference"
    ));
    let mut all: Vec<&str> = with.passes.iter().map(|p| p.name).collect();
    for p in &without.passes {
        if !all.contains(&p.name) {
            all.push(p.name);
        }
    }
    let cell = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3}"));
    for name in all {
        let a = pass_ms(&|r| &r.0, name);
        let b = pass_ms(&|r| &r.1, name);
        s.push_str(&format!(
            "{:<12} {:>10} {:>12} {:>+12.3}\n",
            name,
            cell(a),
            cell(b),
            a.unwrap_or(0.0) - b.unwrap_or(0.0)
        ));
    }
    let ta = median(rounds.iter().map(|r| r.0.total_ms.median).collect());
    let tb = median(rounds.iter().map(|r| r.1.total_ms.median).collect());
    s.push_str(&format!(
        "{:<12} {:>10.3} {:>12.3} {:>+12.3}\n",
        "total",
        ta,
        tb,
        ta - tb
    ));
    let ratios: Vec<f64> = rounds
        .iter()
        .map(|r| r.0.total_ms.median / r.1.total_ms.median.max(1e-9))
        .collect();
    let r = Stats::of(&ratios);
    s.push_str(&format!(
        "distance evaluations per pixel: {:.1} with, {:.1} without ({:.2}x)\n",
        with.evals_per_pixel_mean,
        without.evals_per_pixel_mean,
        with.evals_per_pixel_mean / without.evals_per_pixel_mean.max(1e-9)
    ));
    s.push_str(&format!(
        "the frame with {} takes {:.2}x its time without (rounds {:.2} to {:.2}; a range \
         holding 1 is noise)\n",
        names.join(", "),
        r.median,
        r.min,
        r.max
    ));
    s
}

/// Pass times for several workgroup sizes side by side, the fastest total
/// marked.
pub fn workgroup_table(profiles: &[Profile]) -> String {
    let Some(first) = profiles.first() else {
        return String::new();
    };
    let fastest = profiles
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_ms.median.total_cmp(&b.1.total_ms.median))
        .map(|(i, _)| i);
    let mut s = format!(
        "{} at {}x{}, median GPU ms of {} frames, on {}\n{:<10}",
        first.scene, first.width, first.height, first.frames, first.device, "workgroup"
    );
    for pass in &first.passes {
        s.push_str(&format!(" {:>10}", pass.name));
    }
    s.push_str(&format!(" {:>10}\n", "total"));
    for (i, p) in profiles.iter().enumerate() {
        s.push_str(&format!(
            "{:<10}",
            format!("{}x{}", p.workgroup[0], p.workgroup[1])
        ));
        for pass in &p.passes {
            s.push_str(&format!(" {:>10.3}", pass.ms.median));
        }
        s.push_str(&format!(
            " {:>10.3}{}\n",
            p.total_ms.median,
            if Some(i) == fastest {
                "  <- fastest"
            } else {
                ""
            }
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The interval is the order statistics that cover the median with at
    /// least 90%: with 5 rounds the extremes (1 - 2/32 = 93.75%); with 10
    /// the second from each end (1 - 2·11/1024 = 97.9%; the third would be
    /// 89.1%); with 3 the extremes at 75%.
    #[test]
    fn ratio_intervals_are_order_statistics() {
        let r = Ratio::of(&[1.3, 0.9, 1.1, 1.0, 1.2]);
        assert_eq!((r.median, r.low, r.high, r.rounds), (1.1, 0.9, 1.3, 5));
        assert!((r.confidence - 0.9375).abs() < 1e-12);
        assert!(r.within_noise());
        let ten: Vec<f64> = (1..=10).map(|i| 1.0 + f64::from(i) / 100.0).collect();
        let r = Ratio::of(&ten);
        assert_eq!((r.low, r.high), (1.02, 1.09));
        assert!((r.confidence - (1.0 - 22.0 / 1024.0)).abs() < 1e-12);
        assert!(!r.within_noise(), "every round above 1");
        assert!((r.spread() - 0.035 / 1.055).abs() < 1e-12);
        let r = Ratio::of(&[2.0, 1.0, 3.0]);
        assert_eq!((r.low, r.high), (1.0, 3.0));
        assert!((r.confidence - 0.75).abs() < 1e-12);
        assert_eq!(Ratio::of(&[]).rounds, 0);
        assert!(!Ratio::apart(1.0).within_noise());
        // Past 1023 rounds 2^n once overflowed and the confidence came out
        // NaN: the interval narrows about the median instead.
        let many: Vec<f64> = (0..3000).map(|i| 0.9 + f64::from(i) / 15000.0).collect();
        let r = Ratio::of(&many);
        assert!(
            r.confidence.is_finite() && r.confidence >= CONFIDENCE,
            "{r:?}"
        );
        assert!(r.low > 0.99 && r.high < 1.01, "{r:?}");
    }

    #[test]
    fn stats_take_the_middle() {
        assert_eq!(
            Stats::of(&[3.0, 1.0, 2.0]),
            Stats {
                min: 1.0,
                median: 2.0,
                max: 3.0
            }
        );
        assert_eq!(Stats::of(&[4.0, 1.0, 2.0, 3.0]).median, 2.5);
    }
}
