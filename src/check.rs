//! `marcher check`: the invariants a scene should keep, measured on the
//! device, one line each with a verdict and a hint. A failed invariant is
//! exit 1, so scripts can use it.
//!
//! - `lipschitz`: the distance never grows faster than the point moves
//!   (sampled in pairs of nearby points); for each `Glsl` node against what
//!   it declares, and for the whole scene against 1.
//! - `finite`: no NaN or infinite distance or pixel.
//! - `exhausted`: the share of rays that ran out of steps.
//! - `normals`: the share of hits whose normal does not hold with closer
//!   taps.
//! - `repetition`: repeated children against their cells.
//! - `precision`: the hit epsilon against the float spacing where the
//!   scene is.
//! - `stability`: the eye moved by 1e-4 of its distance to what it looks at
//!   changes the hit or miss of few pixels.

use crate::render::FromScene;
use std::sync::Arc;

use anyhow::Result;
use serde::Serialize;

use crate::render::{CompiledScene, Params, Probe, Renderer, Tally, DEFAULT_WORKGROUP};
use glam::Vec3;

use crate::scene::frame;
use crate::scene::types::{Camera, Node};
use crate::scene::Scene;
use crate::vulkan::Device;

/// How one invariant came out.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    Pass,
    Warn,
    Fail,
}

/// One line of the report.
#[derive(Clone, Debug, Serialize)]
pub struct Finding {
    pub check: &'static str,
    pub verdict: Verdict,
    /// What was measured.
    pub what: String,
    /// What to do about it (empty for a pass).
    pub hint: String,
}

impl std::fmt::Display for Finding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let v = match self.verdict {
            Verdict::Pass => "pass",
            Verdict::Warn => "WARN",
            Verdict::Fail => "FAIL",
        };
        write!(f, "{v:4}  {:<10} {}", self.check, self.what)?;
        if !self.hint.is_empty() {
            write!(f, ": {}", self.hint)?;
        }
        Ok(())
    }
}

/// Some invariants failed (exit 1, after the report).
#[derive(Debug)]
pub struct Failed(pub usize);

impl std::fmt::Display for Failed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} invariant{} failed",
            self.0,
            if self.0 == 1 { "" } else { "s" }
        )
    }
}

impl std::error::Error for Failed {}

/// The share (%) of hits whose normal does not hold with closer taps past
/// which `normals` fails (measured: a thin onion shell 23%, the fractal
/// gallery scene 2.5%, the seed 0.002%).
const UNSTABLE_NORMALS: f64 = 5.0;

/// Repeated children against their cells: one that reaches past its cell
/// is evaluated in the neighbouring cells it reaches (robust march), or
/// cut at the wall (the naive one); one of unknown bounds (a `Glsl` node,
/// an endless shape) cannot be told.
fn repetition(scene: &Scene) -> Finding {
    use crate::scene::bounds;
    let (mut crossing, mut unknown, mut too_far, mut all) = (0, 0, 0, 0);
    scene.file.root.walk(&mut |n| {
        let (needs, b) = match n {
            Node::Repeat { period, of } | Node::RepeatBounded { period, of, .. } => {
                let b = bounds::bounds(of);
                (
                    bounds::copies_needed(*period, b).map(|r| r.iter().any(|a| a != &[0, 0])),
                    b,
                )
            }
            Node::Polar { count, axis, of } => {
                let b = bounds::bounds(of);
                (
                    bounds::polar_copies_needed(*count, *axis, b).map(|r| r > 0),
                    b,
                )
            }
            _ => return,
        };
        all += 1;
        match needs {
            Some(true) => crossing += 1,
            Some(false) => {}
            None if b.is_none() => unknown += 1,
            None => too_far += 1,
        }
    });
    let robust = scene.file.march.robust;
    let (verdict, what, hint) = if too_far > 0 {
        (
            Verdict::Fail,
            format!("{too_far} repeated children reach more than 3 cells or wedges past their own"),
            "marcher evaluates one copy of them, and the copies they reach into are cut: a \
             larger period, or the copies as an explicit union"
                .to_string(),
        )
    } else if crossing > 0 && !robust {
        (
            Verdict::Fail,
            format!("{crossing} repeated children reach past their cells or wedges"),
            "the naive march (`robust: false`) cuts them at the walls".to_string(),
        )
    } else if unknown > 0 {
        (
            Verdict::Pass,
            format!(
                "{unknown} of {all} repetitions have children of unknown bounds (a Glsl node or \
                 an endless shape): they must stay inside their cells"
            ),
            String::new(),
        )
    } else if crossing > 0 {
        (
            Verdict::Pass,
            format!(
                "{crossing} of {all} repeated children reach past their cells or wedges: \
                 evaluated in the neighbouring ones they reach"
            ),
            String::new(),
        )
    } else {
        (
            Verdict::Pass,
            format!("{all} repetitions (grids and polar), each child inside its cell or wedge"),
            String::new(),
        )
    };
    Finding {
        check: "repetition",
        verdict,
        what,
        hint,
    }
}

/// How far ahead the camera looks: to its target where it has one.
fn look_distance(scene: &Scene) -> f32 {
    match &scene.file.camera {
        Camera::Orbit { distance, .. } => *distance,
        Camera::LookAt { eye, target, .. } => (Vec3::from(*target) - Vec3::from(*eye)).length(),
        Camera::Path { .. } => 10.0,
    }
    .max(1e-3)
}

/// float32 where the scene is seen.
struct Seen {
    /// The spacing, as the shaders' spacingAt counts it.
    spacing: f32,
    /// The largest coordinate it is taken at.
    extent: f64,
    /// What that is measured from.
    origin: &'static str,
}

/// As the shaders' spacingAt: 2^-23 of the largest coordinate in the frame
/// the march evaluates in (camera-relative far from the origin,
/// `scene::frame`), plus the largest offset a node's point is moved by,
/// at the eye and where it looks.
fn seen(scene: &Scene, view: &crate::scene::motion::View) -> Seen {
    let centre = view.eye + (view.forward * look_distance(scene)).as_dvec3();
    let anchor = frame::anchor(&scene.file, view.eye);
    let origin = if anchor == glam::DVec3::ZERO {
        "the origin"
    } else {
        "the eye"
    };
    let extent = (view.eye - anchor)
        .abs()
        .max_element()
        .max((centre - anchor).abs().max_element())
        + frame::Frame::of(&scene.file.root).reach(anchor);
    Seen {
        spacing: (extent * f64::from(f32::EPSILON)) as f32,
        extent,
        origin,
    }
}

/// `render`'s warning where the hit epsilon is below float32's spacing
/// where the scene is seen at time `t` (marcher uses the spacing there).
pub fn precision_warning(scene: &Scene, t: f32) -> Option<String> {
    let Seen {
        spacing,
        extent,
        origin,
    } = seen(scene, &scene.view(t));
    let eps = scene.file.march.hit_epsilon;
    (eps < spacing).then(|| {
        format!(
            "the hit epsilon {eps} is below float32's spacing {spacing:.3e} where the scene is \
             ({extent:.3e} from {origin}): marcher uses the spacing there (`marcher check` says \
             more)"
        )
    })
}

/// What to check at.
#[derive(Clone, Debug)]
pub struct CheckConfig {
    pub width: u32,
    pub height: u32,
    pub time: f32,
}

/// A small fixed random source, so a check is repeatable.
struct Rng(u64);

impl Rng {
    fn unit(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 40) as f32) / (1u64 << 24) as f32
    }
    fn signed(&mut self) -> f32 {
        2.0 * self.unit() - 1.0
    }
}

/// The largest |d(p) - d(q)| / |p - q| over pairs of points `h` apart in
/// a box of half-size `r` around `c`: an estimate (from below) of the
/// distance's Lipschitz constant there.
fn lipschitz(device: &Arc<Device>, scene: &Scene, c: [f32; 3], r: f32, t: f32) -> Result<f32> {
    // A scene that moves at four times across its motion: the most of them.
    let mut most = 0.0f32;
    for time in sample_times(scene, t) {
        most = most.max(lipschitz_at(device, scene, c, r, time)?);
    }
    Ok(most)
}

/// The times a check of a moving scene samples: `t`, and three more a
/// quarter of its period apart (over two seconds where it has none); `t`
/// alone for a still scene.
pub fn sample_times(scene: &Scene, t: f32) -> Vec<f32> {
    if !scene.moves() {
        return vec![t];
    }
    let span = crate::scene::motion::period(&scene.file).unwrap_or(2.0);
    (0..4)
        .map(|k| t + (span * f64::from(k) / 4.0) as f32)
        .collect()
}

fn lipschitz_at(device: &Arc<Device>, scene: &Scene, c: [f32; 3], r: f32, t: f32) -> Result<f32> {
    const PAIRS: usize = 8192;
    // Well above the float spacing there, or rounding reads as slope.
    let spacing = c.iter().map(|x| x.abs()).fold(r, f32::max) * f32::EPSILON;
    let h = (r * 1e-3).max(1e-3).max(64.0 * spacing);
    let mut rng = Rng(0x11ce);
    let mut points = Vec::with_capacity(2 * PAIRS);
    for _ in 0..PAIRS {
        let p = [
            c[0] + r * rng.signed(),
            c[1] + r * rng.signed(),
            c[2] + r * rng.signed(),
        ];
        let mut u = [rng.signed(), rng.signed(), rng.signed()];
        let n = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt().max(1e-6);
        u = u.map(|x| x / n);
        points.push(p);
        points.push([p[0] + h * u[0], p[1] + h * u[1], p[2] + h * u[2]]);
    }
    let mut probe = Probe::new(device, scene)?;
    let d = probe.at_time(t).eval(&points)?;
    let mut most = 0.0f32;
    for pair in d.chunks(2) {
        let (a, b) = (pair[0].distance, pair[1].distance);
        // Far-away stand-ins (a NaN taken as no surface) say nothing here.
        if a.is_finite() && b.is_finite() && a.abs() < 1e20 && b.abs() < 1e20 {
            most = most.max((a - b).abs() / h);
        }
    }
    Ok(most)
}

/// The scene's `Glsl` nodes, as (file, declared Lipschitz constant), each
/// file once.
fn glsl_nodes(scene: &Scene) -> Vec<(usize, f32)> {
    let mut v: Vec<(usize, f32)> = Vec::new();
    let mut k = 0;
    scene.file.root.walk(&mut |n| {
        if let Node::Glsl { lipschitz, .. } = n {
            let file = scene.user_nodes[k];
            k += 1;
            if !v.iter().any(|(f, _)| *f == file) {
                v.push((file, *lipschitz));
            }
        }
    });
    v
}

/// Runs every check on a scene.
pub fn check(device: &Arc<Device>, scene: &Scene, cfg: &CheckConfig) -> Result<Vec<Finding>> {
    let mut out = Vec::new();
    let view = scene.view(cfg.time);
    let target_distance = look_distance(scene);
    let centre = view.eye + (view.forward * target_distance).as_dvec3();

    // Each Glsl node against what it declares, in its own frame.
    for (file, declared) in glsl_nodes(scene) {
        let mut alone = scene.clone();
        alone.file.root = Node::Glsl {
            file: scene.user_files[file].written.clone(),
            lipschitz: 1.0,
        };
        alone.user_nodes = vec![file];
        let est = lipschitz(device, &alone, [0.0; 3], 2.0, cfg.time)?;
        let name = scene.user_files[file].written.display().to_string();
        out.push(if est > declared * 1.05 {
            Finding {
                check: "lipschitz",
                verdict: Verdict::Fail,
                what: format!(
                    "the Glsl node `{name}` changes up to {est:.2} times as fast as the point \
                     (sampled), over the {declared} it declares"
                ),
                hint: format!("declare lipschitz: {:.2}", (est * 1.1).max(declared)),
            }
        } else {
            Finding {
                check: "lipschitz",
                verdict: Verdict::Pass,
                what: format!("the Glsl node `{name}`: {est:.2} sampled, {declared} declared"),
                hint: String::new(),
            }
        });
    }
    // The whole scene, where the camera looks.
    let est = lipschitz(
        device,
        scene,
        centre.as_vec3().to_array(),
        target_distance,
        cfg.time,
    )?;
    out.push(Finding {
        check: "lipschitz",
        verdict: if est > 1.05 {
            Verdict::Fail
        } else {
            Verdict::Pass
        },
        what: format!("the scene's distance: at most {est:.3} per unit the point moves (sampled)"),
        hint: if est > 1.05 {
            "some node overestimates its distance: rays may pass through surfaces".into()
        } else {
            String::new()
        },
    });

    // A frame: its tally, and the hit/miss of each pixel.
    let (w, h) = (cfg.width, cfg.height);
    let compiled = CompiledScene::with(scene, true)?;
    let mut renderer = Renderer::new(device, &compiled, [w, h], DEFAULT_WORKGROUP)?;
    let params = Params::shutter(scene, cfg.time, None);
    let frame = renderer.frame_at(&params)?;
    // (Counted at each of motion blur's times.)
    let pixels = u64::from(w) * u64::from(h) * scene.tally_times();
    let share = |n: u32| 100.0 * f64::from(n) / pixels as f64;
    let t: Tally = frame.tally;
    let bad = t.nonfinite_pixels + t.nonfinite_distances;
    out.push(Finding {
        check: "finite",
        verdict: if bad > 0 {
            Verdict::Fail
        } else {
            Verdict::Pass
        },
        what: format!(
            "{} NaN or infinite pixels, {} NaN or infinite distances from Glsl nodes",
            t.nonfinite_pixels, t.nonfinite_distances
        ),
        hint: if t.nonfinite_distances > 0 {
            "a Glsl node's distance is not defined everywhere (marcher takes its NaN as no \
             surface there)"
                .into()
        } else if t.nonfinite_pixels > 0 {
            "some colour overflows (render's PNG shows where: transparent pixels)".into()
        } else {
            String::new()
        },
    });
    let misses = share(t.exhausted_misses);
    out.push(Finding {
        check: "exhausted",
        verdict: if misses > 0.5 {
            Verdict::Fail
        } else if t.exhausted_misses > 0 {
            Verdict::Warn
        } else {
            Verdict::Pass
        },
        what: format!(
            "{} rays ({:.2}%) ran out of steps and show background, {} ({:.2}%) next to a surface \
             shaded as hits",
            t.exhausted_misses,
            misses,
            t.exhausted_hits,
            share(t.exhausted_hits)
        ),
        hint: if t.exhausted_misses > 0 {
            "more `march.max_steps`, or a larger hit epsilon".into()
        } else {
            String::new()
        },
    });

    // Normals: they hold with taps ten times closer.
    let hit_pixels = frame
        .depth
        .as_deref()
        .unwrap_or_default()
        .iter()
        .filter(|d| **d >= 0.0)
        .count()
        .max(1);
    let unstable = 100.0 * f64::from(t.unstable_normals) / hit_pixels as f64;
    out.push(Finding {
        check: "normals",
        verdict: if unstable > UNSTABLE_NORMALS {
            Verdict::Fail
        } else {
            Verdict::Pass
        },
        what: format!(
            "{} of the hits ({unstable:.2}%) have a normal that turns by more than 10 degrees, \
             its gradient a third longer, with taps ten times closer",
            t.unstable_normals
        ),
        hint: if unstable > UNSTABLE_NORMALS {
            "the normal's taps straddle features thinner than they are apart (a thin shell \
             shades in rings): a smaller `march.normal_epsilon`"
                .into()
        } else {
            String::new()
        },
    });

    out.push(repetition(scene));

    let Seen {
        spacing,
        extent,
        origin,
    } = seen(scene, &view);
    let eps = scene.file.march.hit_epsilon;
    // And against the scene where the eye is: within the epsilon of a
    // surface, every ray hits at t = 0.
    let at_eye = Probe::new(device, scene)?.eval(&[view.eye.as_vec3().to_array()])?[0].distance;
    out.push(if at_eye.abs() < eps {
        Finding {
            check: "precision",
            verdict: Verdict::Fail,
            what: format!(
                "the hit epsilon {eps} is larger than the distance from the eye to the scene \
                 ({:.3e}): every ray hits where it starts",
                at_eye.abs()
            ),
            hint: "scale the epsilons with the scene".into(),
        }
    } else if eps < spacing * 1e-3 {
        Finding {
            check: "precision",
            verdict: Verdict::Fail,
            what: format!(
                "the hit epsilon {eps} is far below the float spacing {spacing:.3e} at \
                 {extent:.3e} from {origin}: a number float32 cannot resolve there"
            ),
            hint: format!(
                "marcher raises it to the spacing; write at least {spacing:.1e} to mean what it \
                 says"
            ),
        }
    } else if eps < spacing {
        Finding {
            check: "precision",
            verdict: Verdict::Warn,
            what: format!(
                "the hit epsilon {eps} is below the float spacing {spacing:.3e} at {extent:.3e} \
                 from {origin}"
            ),
            hint: "marcher raises it to the spacing there; move the scene nearer the origin".into(),
        }
    } else {
        Finding {
            check: "precision",
            verdict: Verdict::Pass,
            what: format!(
                "the hit epsilon {eps} is {:.0} float spacings at {extent:.3e} from {origin}",
                eps / spacing
            ),
            hint: String::new(),
        }
    });

    // The eye moved a little: few pixels change between hit and miss.
    let mut moved = params;
    let step = 1e-4 * target_distance;
    for p in &mut moved {
        for k in 0..3 {
            p.eye[k] += p.right[k] * step;
        }
    }
    let other = renderer.frame_at(&moved)?;
    let hits = |f: &crate::render::Frame| -> Vec<bool> {
        f.depth
            .as_deref()
            .unwrap_or_default()
            .iter()
            .map(|d| *d >= 0.0)
            .collect()
    };
    let (a, b) = (hits(&frame), hits(&other));
    let flipped = a.iter().zip(&b).filter(|(x, y)| x != y).count();
    let flipped_share = 100.0 * flipped as f64 / pixels as f64;
    out.push(Finding {
        check: "stability",
        verdict: if flipped_share > 0.1 {
            Verdict::Fail
        } else {
            Verdict::Pass
        },
        what: format!(
            "the eye moved by {step:.2e} changes the hit or miss of {flipped_share:.3}% of pixels"
        ),
        hint: if flipped_share > 0.1 {
            "the picture depends on rounding: a tighter hit epsilon or more steps".into()
        } else {
            String::new()
        },
    });
    Ok(out)
}
