//! The tuner: the cheapest settings of the accuracy knobs whose error
//! against the all-knobs reference meets a target (or the most accurate
//! within a time budget), found by a search over combinations (the knobs
//! interact: a step cap and an epsilon do), each candidate rendered and
//! measured, and the choice confirmed against the scene's own settings.

use std::collections::HashMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use anyhow::Result;

use super::knob::{Knob, Value};
use super::metrics::compare;
use super::sweep::{reference, Renderers};
use super::{Ratio, Timings};
use crate::error::bad_input;
use crate::render::{FromScene, Params};
use crate::scene::types::{Method, NormalEstimator};
use crate::scene::Scene;
use crate::vulkan::Device;

/// What the tuned settings must meet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Target {
    /// Mean FLIP against the all-knobs reference at most this.
    Flip(f64),
    /// PSNR against the all-knobs reference at least this, in dB.
    Psnr(f64),
    /// A frame in at most this many milliseconds, as accurate as can be.
    BudgetMs(f64),
}

impl Target {
    /// Whether `m` meets the target (trust aside: `Measured::trusted_as`).
    pub fn met_by(self, m: &Measured) -> bool {
        match self {
            Target::Flip(t) => m.flip <= t,
            Target::Psnr(t) => m.psnr_db >= t,
            Target::BudgetMs(t) => m.ms <= t,
        }
    }
}

impl std::fmt::Display for Target {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Target::Flip(v) => write!(f, "FLIP at most {v}"),
            Target::Psnr(v) => write!(f, "PSNR at least {v} dB"),
            Target::BudgetMs(v) => write!(f, "a frame in at most {v} ms"),
        }
    }
}

/// `flip=0.02` or `psnr=40`.
pub fn parse_target(arg: &str) -> Result<Target> {
    let (name, value) = arg
        .split_once('=')
        .ok_or_else(|| bad_input(format!("--target `{arg}`: write flip=0.02 or psnr=40")))?;
    let v: f64 = value.trim().parse().map_err(|_| {
        bad_input(format!(
            "--target {arg}: `{}` is not a number",
            crate::scene::source::shown(value)
        ))
    })?;
    match name.trim() {
        "flip" if v > 0.0 && v < 1.0 => Ok(Target::Flip(v)),
        "flip" => Err(bad_input(format!(
            "--target {arg}: FLIP is between 0 and 1; give a target above 0 and below 1"
        ))),
        "psnr" if v.is_finite() && v > 0.0 && v < 200.0 => Ok(Target::Psnr(v)),
        "psnr" => Err(bad_input(format!(
            "--target {arg}: give a PSNR above 0 and below 200 dB"
        ))),
        other => Err(bad_input(format!(
            "--target {arg}: there is no target `{}`; there are flip and psnr",
            crate::scene::source::shown(other)
        ))),
    }
}

/// What the search minimises.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum By {
    /// GPU time on this device (the fastest of a few frames).
    Time,
    /// Distance evaluations per pixel: the same on any device and run.
    Evals,
}

pub struct TuneConfig {
    pub width: u32,
    pub height: u32,
    pub time: f32,
    pub target: Target,
    pub by: By,
    /// Timed frames per measurement (the fastest counts).
    pub frames: u32,
    /// Rounds of the confirming comparison with the scene's own settings.
    pub rounds: u32,
}

impl TuneConfig {
    /// Whether "cheapest" is time on this device: asked for, or a time
    /// budget, which only time can meet.
    pub fn by_time(&self) -> bool {
        self.by == By::Time || matches!(self.target, Target::BudgetMs(_))
    }
}

/// One setting of every knob, measured.
#[derive(Clone, Copy, Debug)]
pub struct Measured {
    pub flip: f64,
    pub psnr_db: f64,
    pub evals_per_pixel: f64,
    /// Milliseconds a frame: in the search the fastest of the timed
    /// frames, in the confirmation the median of the rounds (0 when not
    /// timed).
    pub ms: f64,
    /// The share of pixels (0 to 1) whose ray ran out of steps, and whose
    /// shadow ray did, and whose colour is not finite: what makes a frame
    /// one marcher warns about.
    pub rays_out: f64,
    pub shadows_out: f64,
    pub nonfinite: f64,
}

/// How many more of the pixels (a share) a tuned frame may have with a
/// ray or a shadow ray out of steps than the scene's own: a combination
/// that exhausts more is one marcher would warn about, whatever its FLIP,
/// and is not taken.
pub const MORE_OUT_OF_STEPS: f64 = 0.001;

impl Measured {
    /// Whether a frame can be trusted as far as `own`'s: no more rays or
    /// shadow rays out of steps beyond `MORE_OUT_OF_STEPS`, no more pixels
    /// not finite.
    pub fn trusted_as(&self, own: &Measured) -> bool {
        self.rays_out <= own.rays_out + MORE_OUT_OF_STEPS
            && self.shadows_out <= own.shadows_out + MORE_OUT_OF_STEPS
            && self.nonfinite <= own.nonfinite
    }
}

/// What the tuner found.
pub struct Tuned {
    /// Each knob and the value chosen.
    pub chosen: Vec<(Knob, Value)>,
    /// The scene with them.
    pub scene: Scene,
    /// The scene's own settings and the chosen ones, measured again to
    /// confirm.
    pub own: Measured,
    pub tuned: Measured,
    /// The chosen settings' time relative to the scene's own, in
    /// interleaved rounds.
    pub ratio: Ratio,
    /// How many combinations were rendered.
    pub tried: usize,
}

/// The knobs the tuner turns and their values from the coarsest to the
/// most accurate: the sweep's, but not the fractal's iteration count (it
/// changes the shape, not how it is drawn), not the shadow method (a
/// look), and not the relative epsilon (an alternative to the absolute
/// one, which is turned).
pub fn knobs(scene: &Scene) -> Vec<(Knob, Vec<Value>)> {
    Knob::ALL
        .into_iter()
        .filter(|k| {
            k.applies(scene)
                && !matches!(
                    k,
                    Knob::Iterations | Knob::ShadowMethod | Knob::RelativeEpsilon
                )
        })
        .map(|k| {
            let values = match k {
                Knob::Method => [Method::Relaxed, Method::Fast, Method::Plain]
                    .map(Value::Method)
                    .to_vec(),
                Knob::Normal => [
                    NormalEstimator::Forward,
                    NormalEstimator::Tetrahedral,
                    NormalEstimator::Central,
                ]
                .map(Value::Normal)
                .to_vec(),
                _ => k.default_values(scene),
            };
            (k, values)
        })
        .collect()
}

/// The scene with each knob at the value `state` indexes.
fn with(scene: &Scene, knobs: &[(Knob, Vec<Value>)], state: &[usize]) -> Scene {
    knobs
        .iter()
        .zip(state)
        .fold(scene.clone(), |s, ((k, values), &i)| k.apply(&s, values[i]))
}

struct Search<'a, 'd> {
    renderers: Renderers<'d>,
    scene: &'a Scene,
    knobs: Vec<(Knob, Vec<Value>)>,
    reference: crate::render::Frame,
    cfg: &'a TuneConfig,
    seen: HashMap<Vec<usize>, Measured>,
    stop: &'a AtomicUsize,
    /// The scene's own settings, measured: what a candidate must be
    /// trusted as (`Measured::trusted_as`).
    own: Option<Measured>,
}

impl Search<'_, '_> {
    fn measure(&mut self, scene: &Scene, timed: bool) -> Result<Measured> {
        let params = Params::shutter(scene, self.cfg.time, None);
        let frame = self.renderers.get(scene, true)?.frame_at(&params)?;
        let e = compare(&frame, &self.reference);
        let ms = if timed {
            self.renderers.time(
                &mut Timings::default(),
                scene,
                self.cfg.time,
                self.cfg.frames,
            )?
        } else {
            0.0
        };
        let pixels = f64::from(frame.width) * f64::from(frame.height);
        let share = |n: u32| f64::from(n) / pixels.max(1.0);
        let t = &frame.tally;
        Ok(Measured {
            flip: e.flip,
            psnr_db: e.psnr_db,
            evals_per_pixel: super::mean_evals(frame.evals.as_deref().unwrap_or_default()),
            ms,
            rays_out: share(t.exhausted_misses + t.exhausted_hits),
            shadows_out: share(t.exhausted_shadows),
            nonfinite: share(t.nonfinite_pixels),
        })
    }

    fn eval(&mut self, state: &[usize]) -> Result<Measured> {
        if self.stop.load(Ordering::Relaxed) != 0 {
            return Err(crate::interrupt::Interrupted("the tuner stopped".into()).into());
        }
        if let Some(m) = self.seen.get(state) {
            return Ok(*m);
        }
        let timed = self.cfg.by_time();
        let scene = with(self.scene, &self.knobs, state);
        let m = self.measure(&scene, timed)?;
        log::info!(
            "tune: tried {}: FLIP {:.4}, {:.1} evaluations per pixel, {:.2} ms",
            describe(&self.knobs, state),
            m.flip,
            m.evals_per_pixel,
            m.ms
        );
        self.seen.insert(state.to_vec(), m);
        Ok(m)
    }

    fn cost(&self, m: &Measured) -> f64 {
        if self.cfg.by_time() {
            m.ms
        } else {
            m.evals_per_pixel
        }
    }

    fn meets(&self, m: &Measured) -> bool {
        self.trusted(m) && self.cfg.target.met_by(m)
    }

    fn trusted(&self, m: &Measured) -> bool {
        self.own.as_ref().is_none_or(|own| m.trusted_as(own))
    }

    /// The states one step coarser (or, `finer`, more accurate) in one knob.
    fn neighbours(&self, state: &[usize], finer: bool) -> Vec<Vec<usize>> {
        (0..state.len())
            .filter_map(|k| {
                let mut s = state.to_vec();
                if finer {
                    (s[k] + 1 < self.knobs[k].1.len()).then(|| {
                        s[k] += 1;
                        s
                    })
                } else {
                    (s[k] > 0).then(|| {
                        s[k] -= 1;
                        s
                    })
                }
            })
            .collect()
    }

    /// An error target: from every knob at its most accurate, take the
    /// cheapest of the one-knob coarser steps whose combination (as
    /// rendered) still meets the target, until none does; the answer is
    /// the cheapest combination rendered on the way that meets it.
    fn for_target(&mut self) -> Result<Vec<usize>> {
        let mut state: Vec<usize> = self.knobs.iter().map(|(_, v)| v.len() - 1).collect();
        let start = self.eval(&state)?;
        if !self.trusted(&start) {
            return Err(bad_input(format!(
                "no setting meets {}: even with every knob at its most accurate {:.2}% of the rays \
                 and {:.2}% of the shadow rays run out of steps, more than with the scene's own",
                self.cfg.target,
                100.0 * start.rays_out,
                100.0 * start.shadows_out
            )));
        }
        if !self.meets(&start) {
            return Err(bad_input(format!(
                "no setting meets {}: every knob at its most accurate gives FLIP {:.4}, PSNR {:.1} dB \
                 against the all-knobs reference (a looser target, or a larger --width/--height)",
                self.cfg.target, start.flip, start.psnr_db
            )));
        }
        loop {
            let mut best: Option<(Vec<usize>, Measured)> = None;
            for n in self.neighbours(&state, false) {
                let m = self.eval(&n)?;
                if self.meets(&m)
                    && best
                        .as_ref()
                        .is_none_or(|(_, b)| self.cost(&m) < self.cost(b))
                {
                    best = Some((n, m));
                }
            }
            // Any coarser step that meets the target is taken, the cheapest
            // first: a coarser value is never more work (fewer steps,
            // samples or evaluations), though by time the saving of one
            // step may be within noise.
            match best {
                Some((n, _)) => state = n,
                None => break,
            }
        }
        // The walk ends where no coarser step meets the target, but a state
        // passed on the way (or a neighbour rendered and left) may cost
        // less: the cheapest of all rendered that meets it is the answer.
        let cheapest = self
            .seen
            .iter()
            .filter(|(_, m)| self.meets(m))
            // Ties (by evaluations, knobs that change none) go to the lower
            // FLIP, then the same state every run (`seen` has no order).
            .min_by(|(sa, a), (sb, b)| {
                self.cost(a)
                    .total_cmp(&self.cost(b))
                    .then(a.flip.total_cmp(&b.flip))
                    .then_with(|| sa.cmp(sb))
            })
            .map(|(s, _)| s.clone());
        Ok(cheapest.unwrap_or(state))
    }

    /// A time budget: from every knob at its most accurate, step the knob
    /// that saves the most time for the least FLIP until the frame fits;
    /// then take any more accurate step that still fits.
    fn for_budget(&mut self) -> Result<Vec<usize>> {
        let mut state: Vec<usize> = self.knobs.iter().map(|(_, v)| v.len() - 1).collect();
        let mut current = self.eval(&state)?;
        while !self.meets(&current) {
            let mut best: Option<(Vec<usize>, Measured, f64)> = None;
            for n in self.neighbours(&state, false) {
                let m = self.eval(&n)?;
                if !self.trusted(&m) {
                    continue;
                }
                let saved = current.ms - m.ms;
                let worse = (m.flip - current.flip).max(1e-6);
                let value = saved / worse;
                if best.as_ref().is_none_or(|(_, _, v)| value > *v) {
                    best = Some((n, m, value));
                }
            }
            match best {
                Some((n, m, _)) => {
                    state = n;
                    current = m;
                }
                None => {
                    return Err(bad_input(format!(
                        "no setting meets {}: the cheapest found whose rays do not run out of \
                         steps more than the scene's own takes {:.2} ms here",
                        self.cfg.target, current.ms
                    )))
                }
            }
        }
        loop {
            let mut best: Option<(Vec<usize>, Measured)> = None;
            for n in self.neighbours(&state, true) {
                let m = self.eval(&n)?;
                if self.meets(&m)
                    && m.flip < current.flip
                    && best.as_ref().is_none_or(|(_, b)| m.flip < b.flip)
                {
                    best = Some((n, m));
                }
            }
            match best {
                Some((n, m)) => {
                    state = n;
                    current = m;
                }
                None => return Ok(state),
            }
        }
    }
}

/// `knob=value` for each knob, as the log says it.
fn describe(knobs: &[(Knob, Vec<Value>)], state: &[usize]) -> String {
    knobs
        .iter()
        .zip(state)
        .map(|((k, v), &i)| format!("{}={}", k.name(), v[i]))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Runs the search, then confirms its choice: the chosen settings and the
/// scene's own rendered again against the reference, and timed in
/// `rounds` interleaved rounds.
pub fn tune(
    device: &Arc<Device>,
    scene: &Scene,
    cfg: &TuneConfig,
    stop: &AtomicUsize,
) -> Result<Tuned> {
    let mut renderers = Renderers {
        device,
        width: cfg.width,
        height: cfg.height,
        cache: HashMap::new(),
    };
    let reference_scene = reference(scene);
    let reference = renderers
        .get(&reference_scene, true)?
        .frame_at(&Params::shutter(&reference_scene, cfg.time, None))?;
    let mut search = Search {
        renderers,
        scene,
        knobs: knobs(scene),
        reference,
        cfg,
        seen: HashMap::new(),
        stop,
        own: None,
    };
    search.own = Some(search.measure(scene, false)?);
    let state = match cfg.target {
        Target::BudgetMs(_) => search.for_budget()?,
        _ => search.for_target()?,
    };
    let tried = search.seen.len();
    let tuned_scene = with(scene, &search.knobs, &state);
    let chosen: Vec<(Knob, Value)> = search
        .knobs
        .iter()
        .zip(&state)
        .map(|((k, v), &i)| (*k, v[i]))
        .collect();

    // The confirmation: both measured afresh, timed in interleaved rounds.
    let mut own = search.measure(scene, false)?;
    let mut tuned = search.measure(&tuned_scene, false)?;
    let (mut own_t, mut tuned_t) = (Timings::default(), Timings::default());
    let mut ratios = Vec::new();
    let (mut own_ms, mut tuned_ms) = (Vec::new(), Vec::new());
    for _ in 0..cfg.rounds.max(1) {
        if stop.load(Ordering::Relaxed) != 0 {
            return Err(crate::interrupt::Interrupted("the tuner stopped".into()).into());
        }
        let a = search
            .renderers
            .time(&mut own_t, scene, cfg.time, cfg.frames)?;
        let b = search
            .renderers
            .time(&mut tuned_t, &tuned_scene, cfg.time, cfg.frames)?;
        let c = search
            .renderers
            .time(&mut own_t, scene, cfg.time, cfg.frames)?;
        ratios.push(b / (0.5 * (a + c)));
        own_ms.push(0.5 * (a + c));
        tuned_ms.push(b);
    }
    // Each the median of its rounds (a round's time the fastest of its
    // frames), as the ratio is of the rounds' ratios: the fastest frame of
    // all would set a lucky moment of one against the other's rounds.
    own.ms = super::Stats::of(&own_ms).median;
    tuned.ms = super::Stats::of(&tuned_ms).median;
    Ok(Tuned {
        chosen,
        scene: tuned_scene,
        own,
        tuned,
        ratio: Ratio::of(&ratios),
        tried,
    })
}

/// An item of a bracketed list in scene text: its byte span, comments
/// and whitespace around it left out.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Item {
    start: usize,
    end: usize,
}

/// The items of the list whose opening bracket is at `open` (`(`, `[` or
/// `{`), and where it closes; strings and comments are skipped.
/// Where the comment at `i` (`//` to the line's end, or `/* */`) ends.
fn past_comment(b: &[u8], mut i: usize) -> usize {
    if b.get(i + 1) == Some(&b'/') {
        while i < b.len() && b[i] != b'\n' {
            i += 1;
        }
        return i;
    }
    i += 2;
    while i + 1 < b.len() && !(b[i] == b'*' && b[i + 1] == b'/') {
        i += 1;
    }
    i + 2
}

fn items(src: &str, open: usize) -> Option<(Vec<Item>, usize)> {
    let b = src.as_bytes();
    let mut i = open + 1;
    let mut depth = 0usize;
    let mut out = Vec::new();
    let mut current: Option<Item> = None;
    let mark = |current: &mut Option<Item>, start: usize, end: usize| match current {
        Some(item) => item.end = end,
        None => *current = Some(Item { start, end }),
    };
    while i < b.len() {
        match b[i] {
            b'/' if matches!(b.get(i + 1), Some(b'/' | b'*')) => i = past_comment(b, i),
            b'"' => {
                let start = i;
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    i += if b[i] == b'\\' { 2 } else { 1 };
                }
                i += 1;
                mark(&mut current, start, i.min(b.len()));
            }
            b'(' | b'[' | b'{' => {
                mark(&mut current, i, i + 1);
                depth += 1;
                i += 1;
            }
            b')' | b']' | b'}' => {
                if depth == 0 {
                    out.extend(current.take());
                    return Some((out, i));
                }
                depth -= 1;
                i += 1;
                mark(&mut current, i - 1, i);
            }
            b',' if depth == 0 => {
                out.extend(current.take());
                i += 1;
            }
            c if c.is_ascii_whitespace() => i += 1,
            _ => {
                mark(&mut current, i, i + 1);
                i += 1;
            }
        }
    }
    None
}

/// A field of `Scene(...)`: its name, the item, and where its value starts.
type Field = (String, Item, usize);

/// The `Scene(...)` list's fields, and where the list closes.
fn fields(src: &str) -> Option<(Vec<Field>, usize)> {
    // The first bracket outside comments opens `Scene(`.
    let b = src.as_bytes();
    let mut i = 0;
    let open = loop {
        match b.get(i)? {
            b'/' if matches!(b.get(i + 1), Some(b'/' | b'*')) => i = past_comment(b, i),
            b'(' => break i,
            _ => i += 1,
        }
    };
    let (list, close) = items(src, open)?;
    let mut out = Vec::new();
    for item in list {
        let text = &src[item.start..item.end];
        let (name, _) = text.split_once(':')?;
        let name = name.trim();
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return None;
        }
        let colon = item.start + text.find(':')? + 1;
        let value = colon + (src[colon..item.end].len() - src[colon..item.end].trim_start().len());
        out.push((name.to_string(), item, value));
    }
    Some((out, close))
}

/// The `march:` block with every field written.
pub fn march_text(m: &crate::scene::types::March) -> String {
    let mut s = format!(
        "(method: {:?}, max_steps: {}, max_distance: {}, hit_epsilon: {}, normal: {:?}",
        m.method, m.max_steps, m.max_distance, m.hit_epsilon, m.normal
    );
    if let Some(e) = m.normal_epsilon {
        s.push_str(&format!(", normal_epsilon: {e}"));
    }
    s.push_str(&format!(
        ", relative_epsilon: {}, shadow_steps: {}",
        m.relative_epsilon, m.shadow_steps
    ));
    if let Some(e) = m.shadow_epsilon {
        s.push_str(&format!(", shadow_epsilon: {e}"));
    }
    s.push_str(&format!(", robust: {})", m.robust));
    s
}

/// An effect the tuner turns, as the scene file writes it.
pub fn effect_text(e: &crate::scene::types::Effect) -> Option<String> {
    use crate::scene::types::Effect;
    match e {
        Effect::AntiAliasing { samples } => Some(format!("AntiAliasing(samples: {samples})")),
        Effect::Reflections { bounces } => Some(format!("Reflections(bounces: {bounces})")),
        Effect::AmbientOcclusion {
            samples,
            distance,
            strength,
        } => Some(format!(
            "AmbientOcclusion(samples: {samples}, distance: {distance}, strength: {strength})"
        )),
        _ => None,
    }
}

/// The effects the tuner changed: those of `tuned` it turns that differ
/// from the scene's own (an added anti-aliasing of one sample is none).
pub fn changed_effects(
    own: &crate::scene::types::SceneFile,
    tuned: &crate::scene::types::SceneFile,
) -> Vec<crate::scene::types::Effect> {
    use crate::scene::types::Effect;
    tuned
        .effects
        .iter()
        .filter(|e| effect_text(e).is_some() && !own.effects.contains(e))
        .filter(|e| {
            !matches!(e, Effect::AntiAliasing { samples: 1 })
                || own.effects.iter().any(|o| o.kind() == e.kind())
        })
        .cloned()
        .collect()
}

/// The scene's text with the tuned `march:` block and effects in place of
/// its own (added where it has none), everything else as written; checked
/// by reading it back (as a file at `path`): it must load with exactly the
/// tuned settings.
pub fn rewrite(
    source: &str,
    own: &crate::scene::types::SceneFile,
    tuned: &crate::scene::types::SceneFile,
    path: &std::path::Path,
) -> Result<String> {
    let cannot = || {
        bad_input(format!(
            "cannot place the tuned settings in a copy of the scene's text; paste the printed \
             `march:` block into {} by hand",
            path.display()
        ))
    };
    let (fields, close) = fields(source).ok_or_else(cannot)?;
    // Edits as (start, end, text), applied from the last.
    let mut edits: Vec<(usize, usize, String)> = Vec::new();
    let march = march_text(&tuned.march);
    match fields.iter().find(|(n, _, _)| n == "march") {
        Some((_, item, value)) => edits.push((*value, item.end, march)),
        None => {
            let at = fields.last().map_or(close, |(_, item, _)| item.end);
            edits.push((at, at, format!(",\n    march: {march}")));
        }
    }
    let changed = changed_effects(own, tuned);
    if !changed.is_empty() {
        match fields.iter().find(|(n, _, _)| n == "effects") {
            Some((_, item, value)) => {
                let open = *value;
                if source.as_bytes().get(open) != Some(&b'[') {
                    return Err(cannot());
                }
                let (list, list_close) = items(source, open).ok_or_else(cannot)?;
                let mut added = Vec::new();
                for e in &changed {
                    let text = effect_text(e).expect("a tuned effect");
                    let name = e.kind().name();
                    let existing = list.iter().find(|it| {
                        let t = &source[it.start..it.end];
                        t.strip_prefix(name)
                            .is_some_and(|rest| rest.trim_start().starts_with('('))
                    });
                    match existing {
                        Some(it) => edits.push((it.start, it.end, text)),
                        None => added.push(text),
                    }
                }
                if !added.is_empty() {
                    let at = list.last().map_or(list_close, |it| it.end);
                    let sep = if list.is_empty() { "" } else { ", " };
                    edits.push((at, at, format!("{sep}{}", added.join(", "))));
                }
                let _ = item;
            }
            None => {
                let list: Vec<String> = changed.iter().filter_map(effect_text).collect();
                let at = fields.last().map_or(close, |(_, item, _)| item.end);
                edits.push((at, at, format!(",\n    effects: [{}]", list.join(", "))));
            }
        }
    }
    edits.sort_by_key(|e| std::cmp::Reverse(e.0));
    let mut text = source.to_string();
    for (start, end, with) in edits {
        text.replace_range(start..end, &with);
    }
    let back = Scene::from_source(&text, path)
        .map_err(|e| bad_input(format!("the tuned copy would not load from there: {e}")))?;
    // Anti-aliasing of one sample is the same as none.
    let effective = |effects: &[crate::scene::types::Effect]| -> Vec<crate::scene::types::Effect> {
        effects
            .iter()
            .filter(|e| !matches!(e, crate::scene::types::Effect::AntiAliasing { samples: 1 }))
            .cloned()
            .collect()
    };
    let (a, b) = (effective(&back.file.effects), effective(&tuned.effects));
    let same_effects = a.len() == b.len() && b.iter().all(|e| a.contains(e));
    if back.file.march != tuned.march || !same_effects || back.file.root != own.root {
        return Err(cannot());
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The tuned settings go into a copy of the text, comments and the
    /// rest kept, and the copy reads back with exactly them: a `march:`
    /// replaced or added, an effect replaced or added to the list.
    #[test]
    fn the_copy_has_the_tuned_settings_and_the_rest_as_written() {
        use crate::scene::types::Effect;
        let path = std::path::Path::new("scenes/x.ron");
        for source in [
            // A march block and effects, with comments in and around them.
            "// a comment (with a bracket\nScene(\n    effects: [Shadows(Soft(k: 8)), /* aa */ AntiAliasing(samples: 4)],\n    \
             march: (max_steps: 50, /* ) */ hit_epsilon: 0.01), // steps\n    root: Sphere(radius: 1),\n)\n",
            // Neither, and no trailing comma.
            "Scene(root: Sphere(radius: 1))",
            // Effects without the one to change.
            "Scene(effects: [Shadows(Hard)], root: Union([Sphere(radius: 1), Box(size: (1, 1, 1))]),)",
        ] {
            let own = Scene::from_source(source, path).unwrap();
            let mut tuned = own.clone();
            tuned.file.march.max_steps = 77;
            tuned.file.march.hit_epsilon = 0.003;
            tuned.file.march.normal_epsilon = Some(0.0001);
            tuned.file.effects.retain(|e| !matches!(e, Effect::AntiAliasing { .. }));
            tuned.file.effects.push(Effect::AntiAliasing { samples: 2 });
            let text = rewrite(source, &own.file, &tuned.file, path).unwrap_or_else(|e| panic!("{e}\n{source}"));
            let back = Scene::from_source(&text, path).unwrap();
            assert_eq!(back.file.march.max_steps, 77, "{text}");
            assert_eq!(back.file.march, tuned.file.march);
            assert!(back.file.effects.contains(&Effect::AntiAliasing { samples: 2 }), "{text}");
            assert_eq!(back.file.root, own.file.root);
            if source.starts_with("//") {
                assert!(text.starts_with("// a comment (with a bracket\nScene(") && text.contains("/* aa */"), "{text}");
                assert!(text.contains("Shadows(Soft(k: 8))"), "{text}");
            }
        }
    }

    #[test]
    fn a_frame_with_more_rays_out_of_steps_is_not_trusted() {
        let m = |rays_out, shadows_out, nonfinite| Measured {
            flip: 0.0,
            psnr_db: 40.0,
            evals_per_pixel: 10.0,
            ms: 1.0,
            rays_out,
            shadows_out,
            nonfinite,
        };
        let own = m(0.002, 0.019, 0.0);
        assert!(own.trusted_as(&own));
        assert!(m(0.0, 0.0, 0.0).trusted_as(&own));
        assert!(m(0.0025, 0.0195, 0.0).trusted_as(&own));
        // The tuned fractal of one run: 2% of rays, 7.6% of shadow rays.
        assert!(!m(0.0197, 0.0756, 0.0).trusted_as(&own));
        assert!(!m(0.002, 0.0756, 0.0).trusted_as(&own));
        assert!(!m(0.0197, 0.019, 0.0).trusted_as(&own));
        assert!(!m(0.0, 0.0, 0.0001).trusted_as(&own));
    }

    #[test]
    fn targets_parse_and_absurd_ones_are_refused() {
        assert_eq!(parse_target("flip=0.02").unwrap(), Target::Flip(0.02));
        assert_eq!(parse_target("psnr=40").unwrap(), Target::Psnr(40.0));
        for (arg, needle) in [
            ("flip", "write flip=0.02"),
            ("flip=abc", "not a number"),
            ("flip=0", "above 0 and below 1"),
            ("flip=1.5", "above 0 and below 1"),
            ("psnr=-3", "above 0"),
            ("psnr=inf", "above 0"),
            ("ssim=0.9", "there is no target `ssim`"),
        ] {
            let e = parse_target(arg).unwrap_err().to_string();
            assert!(e.contains(needle), "{arg}: {e}");
        }
    }
}
