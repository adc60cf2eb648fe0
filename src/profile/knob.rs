//! The accuracy knobs a sweep turns: what each is, where it applies, its
//! default values and most accurate one, how it is set on a scene, and how
//! `--knobs`, `--values` and `--range` name them.

use anyhow::Result;

use crate::error::bad_input;
use crate::scene::types::{
    Effect, EffectKind, Method, Node, NormalEstimator, SceneFile, ShadowMethod,
};
use crate::scene::Scene;

/// A knob's value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    Number(f64),
    Normal(NormalEstimator),
    Shadow(ShadowMethod),
    Method(Method),
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Number(v) => write!(f, "{v}"),
            Value::Normal(n) => write!(f, "{n:?}"),
            Value::Shadow(m) => write!(f, "{m:?}"),
            Value::Method(m) => write!(f, "{m:?}"),
        }
    }
}

impl Value {
    fn number(self) -> f64 {
        match self {
            Value::Number(v) => v,
            Value::Normal(_) | Value::Shadow(_) | Value::Method(_) => 0.0,
        }
    }
}

/// The accuracy knobs, by the names `--knobs`, `--values` and `--range`
/// take: each knows its name, whether it is a count, where it applies,
/// the values swept by default, and how it is set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, clap::ValueEnum)]
#[value(rename_all = "kebab-case")]
pub enum Knob {
    /// Plain sphere tracing or the fast method (`march.method`).
    Method,
    Epsilon,
    RelativeEpsilon,
    Steps,
    Distance,
    Normal,
    NormalEpsilon,
    ShadowSteps,
    ShadowEpsilon,
    ShadowMethod,
    Bounces,
    AoSamples,
    AaSamples,
    Iterations,
}

/// What a knob's values are.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A positive number.
    Number,
    /// A whole, positive number (ranges round to integers).
    Count,
    /// A normal estimator's name.
    NormalEstimator,
    /// A shadow method's name.
    ShadowMethod,
    /// A march method's name.
    MarchMethod,
}

impl Knob {
    pub const ALL: [Knob; 14] = [
        Knob::Epsilon,
        Knob::RelativeEpsilon,
        Knob::Steps,
        Knob::Distance,
        Knob::Normal,
        Knob::NormalEpsilon,
        Knob::ShadowSteps,
        Knob::ShadowEpsilon,
        Knob::ShadowMethod,
        Knob::Bounces,
        Knob::AoSamples,
        Knob::AaSamples,
        Knob::Iterations,
        Knob::Method,
    ];

    /// The name the command line takes.
    pub fn name(self) -> &'static str {
        match self {
            Knob::Method => "method",
            Knob::Epsilon => "epsilon",
            Knob::RelativeEpsilon => "relative-epsilon",
            Knob::Steps => "steps",
            Knob::Distance => "distance",
            Knob::Normal => "normal",
            Knob::NormalEpsilon => "normal-epsilon",
            Knob::ShadowSteps => "shadow-steps",
            Knob::ShadowEpsilon => "shadow-epsilon",
            Knob::ShadowMethod => "shadow-method",
            Knob::Bounces => "bounces",
            Knob::AoSamples => "ao-samples",
            Knob::AaSamples => "aa-samples",
            Knob::Iterations => "iterations",
        }
    }

    /// The knob of a name, or `None`.
    pub fn named(name: &str) -> Option<Knob> {
        Knob::ALL.into_iter().find(|k| k.name() == name)
    }

    pub fn kind(self) -> Kind {
        match self {
            Knob::Epsilon
            | Knob::RelativeEpsilon
            | Knob::Distance
            | Knob::NormalEpsilon
            | Knob::ShadowEpsilon => Kind::Number,
            Knob::Steps
            | Knob::ShadowSteps
            | Knob::Bounces
            | Knob::AoSamples
            | Knob::AaSamples
            | Knob::Iterations => Kind::Count,
            Knob::Normal => Kind::NormalEstimator,
            Knob::ShadowMethod => Kind::ShadowMethod,
            Knob::Method => Kind::MarchMethod,
        }
    }

    /// Whether the knob changes anything in this scene.
    pub fn applies(self, scene: &Scene) -> bool {
        match self {
            Knob::ShadowSteps | Knob::ShadowEpsilon | Knob::ShadowMethod => {
                scene.has_effect(EffectKind::Shadows)
            }
            Knob::Bounces => scene.has_effect(EffectKind::Reflections),
            Knob::AoSamples => scene.has_effect(EffectKind::AmbientOcclusion),
            Knob::Iterations => fractal_iterations(&scene.file.root).is_some(),
            Knob::Method
            | Knob::Epsilon
            | Knob::RelativeEpsilon
            | Knob::Steps
            | Knob::Distance
            | Knob::Normal
            | Knob::NormalEpsilon
            | Knob::AaSamples => true,
        }
    }

    /// The knob's most accurate value in this scene: its own reference
    /// renders the scene with this value and every other knob at the
    /// scene's own, and the all-knobs reference (`sweep::reference`) has it
    /// too (an epsilon, which the reference sets with the relative one at
    /// 0, aside). The method is plain sphere tracing, the estimator central
    /// differences; the shadow method stays the scene's own (the methods
    /// are different looks, none the truth of the others).
    pub fn accurate(self, scene: &Scene) -> Value {
        let f = &scene.file;
        match self {
            Knob::Method => Value::Method(Method::Plain),
            Knob::Epsilon => Value::Number(1e-5),
            Knob::RelativeEpsilon => Value::Number(0.125),
            Knob::Steps => Value::Number(4000.0),
            Knob::Distance => Value::Number(f64::from(f.march.max_distance) * 4.0),
            Knob::Normal => Value::Normal(NormalEstimator::Central),
            Knob::NormalEpsilon => Value::Number(1e-4),
            Knob::ShadowSteps => Value::Number(1024.0),
            Knob::ShadowEpsilon => Value::Number(1e-5),
            Knob::ShadowMethod => Value::Shadow(
                f.effects
                    .iter()
                    .find_map(|e| match e {
                        Effect::Shadows(s) => Some(s.method()),
                        _ => None,
                    })
                    .unwrap_or(ShadowMethod::Soft),
            ),
            Knob::Bounces => {
                let own = f
                    .effects
                    .iter()
                    .find_map(|e| match e {
                        Effect::Reflections { bounces } => Some(*bounces),
                        _ => None,
                    })
                    .unwrap_or(1);
                Value::Number(f64::from(
                    (own + 2).min(crate::interface::limits::MAX_BOUNCES),
                ))
            }
            Knob::AoSamples => Value::Number(32.0),
            Knob::AaSamples => Value::Number(f64::from(scene.samples().max(16))),
            Knob::Iterations => Value::Number(f64::from(fractal_iterations(&f.root).unwrap_or(1))),
        }
    }

    /// The values swept when the user names none: from the coarsest to the
    /// most accurate (`accurate`), so that each knob's curve against its
    /// own reference ends at 0.
    pub fn default_values(self, scene: &Scene) -> Vec<Value> {
        let mut values = self.default_range(scene);
        let accurate = self.accurate(scene);
        // A numeric range runs from the coarse end to the fine one: what
        // lies at or past the accurate value goes (a fractal whose ray is 10
        // long has 40 as its accurate length, and 80 would follow it).
        let number = |v: &Value| match v {
            Value::Number(x) => Some(*x),
            _ => None,
        };
        if let (Some(a), Some(first), Some(last)) = (
            number(&accurate),
            values.first().and_then(number),
            values.last().and_then(number),
        ) {
            let ascending = first < last;
            values.retain(|v| {
                number(v).is_some_and(|x| if ascending { x < a } else { x > a })
                    || (first == last && number(v) != Some(a))
            });
        }
        if !values.contains(&accurate) {
            values.push(accurate);
        }
        values
    }

    fn default_range(self, scene: &Scene) -> Vec<Value> {
        let n = |v: &[f64]| v.iter().map(|x| Value::Number(*x)).collect();
        match self {
            Knob::Method => [Method::Plain, Method::Fast, Method::Relaxed]
                .map(Value::Method)
                .to_vec(),
            Knob::Epsilon => n(&[0.1, 0.03, 0.01, 0.003, 0.001, 0.0003, 0.0001]),
            Knob::RelativeEpsilon => n(&[8.0, 4.0, 2.0, 1.0, 0.5, 0.25]),
            Knob::Steps => n(&[16.0, 32.0, 64.0, 100.0, 200.0, 400.0]),
            Knob::Distance => n(&[10.0, 20.0, 40.0, 80.0]),
            Knob::Normal => vec![
                Value::Normal(NormalEstimator::Forward),
                Value::Normal(NormalEstimator::Central),
                Value::Normal(NormalEstimator::Tetrahedral),
            ],
            Knob::NormalEpsilon => n(&[0.03, 0.01, 0.003, 0.001, 0.0003, 0.0001]),
            Knob::ShadowSteps => n(&[8.0, 16.0, 32.0, 64.0, 128.0]),
            Knob::ShadowEpsilon => n(&[0.03, 0.01, 0.003, 0.001, 0.0003]),
            Knob::ShadowMethod => ShadowMethod::ALL.into_iter().map(Value::Shadow).collect(),
            Knob::Bounces => n(&[1.0, 2.0, 3.0, 4.0]),
            Knob::AoSamples | Knob::AaSamples => n(&[1.0, 2.0, 4.0, 8.0, 16.0]),
            Knob::Iterations => {
                let own = fractal_iterations(&scene.file.root).unwrap_or(1);
                (1..=own).map(|i| Value::Number(f64::from(i))).collect()
            }
        }
    }

    /// The scene with this knob set to `value`.
    pub fn apply(self, scene: &Scene, value: Value) -> Scene {
        let mut s = scene.clone();
        let f = &mut s.file;
        let num = value.number();
        match self {
            Knob::Method => {
                if let Value::Method(m) = value {
                    f.march.method = m;
                }
            }
            Knob::Epsilon => f.march.hit_epsilon = num as f32,
            Knob::RelativeEpsilon => {
                // Relative alone: the absolute floor well below it.
                f.march.relative_epsilon = num as f32;
                f.march.hit_epsilon = 1e-6;
            }
            Knob::Steps => f.march.max_steps = num as u32,
            Knob::Distance => f.march.max_distance = num as f32,
            Knob::Normal => {
                if let Value::Normal(n) = value {
                    f.march.normal = n;
                }
            }
            Knob::NormalEpsilon => f.march.normal_epsilon = Some(num as f32),
            Knob::ShadowSteps => f.march.shadow_steps = num as u32,
            Knob::ShadowEpsilon => f.march.shadow_epsilon = Some(num as f32),
            Knob::ShadowMethod => {
                if let Value::Shadow(m) = value {
                    let k = shadow_k(f);
                    set_effect(f, Effect::Shadows(m.with_k(k)));
                }
            }
            Knob::Bounces => set_effect(
                f,
                Effect::Reflections {
                    bounces: num as u32,
                },
            ),
            Knob::AoSamples => {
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
            Knob::AaSamples => set_effect(
                f,
                Effect::AntiAliasing {
                    samples: num as u32,
                },
            ),
            Knob::Iterations => set_iterations(&mut f.root, num as u32),
        }
        s
    }
}

/// The largest fractal iteration count in the tree, if it has a fractal.
pub(super) fn fractal_iterations(node: &Node) -> Option<u32> {
    let mut best = None;
    node.walk(&mut |n| {
        if let Node::Menger { iterations, .. } | Node::Mandelbulb { iterations, .. } = n {
            best = Some(best.map_or(*iterations, |b: u32| b.max(*iterations)));
        }
    });
    best
}

pub(super) fn set_effect(file: &mut SceneFile, effect: Effect) {
    let kind = effect.kind();
    file.effects.retain(|e| e.kind() != kind);
    file.effects.push(effect);
}

pub(super) fn set_iterations(node: &mut Node, value: u32) {
    node.walk_mut(&mut |n| {
        if let Node::Menger { iterations, .. } | Node::Mandelbulb { iterations, .. } = n {
            *iterations = value;
        }
    });
}

pub(super) fn shadow_k(file: &SceneFile) -> f32 {
    file.effects
        .iter()
        .find_map(|e| match e {
            Effect::Shadows(s) => s.k(),
            _ => None,
        })
        .unwrap_or(16.0)
}

/// The knob named, or a list of the valid names.
fn knob_named(name: &str) -> Result<Knob> {
    Knob::named(name).ok_or_else(|| {
        let names: Vec<&str> = Knob::ALL.iter().map(|k| k.name()).collect();
        bad_input(format!(
            "there is no knob `{}`; the knobs are {}",
            crate::scene::source::shown(name),
            names.join(", ")
        ))
    })
}

fn parse_number(knob: Knob, s: &str) -> Result<f64> {
    let knob = knob.name();
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| bad_input(format!("`{s}` is not a number (for {knob})")))?;
    if !v.is_finite() || v <= 0.0 {
        return Err(bad_input(format!("{knob}: {s} must be a positive number")));
    }
    Ok(v)
}

/// `KNOB=...` split, with the knob checked.
fn knob_arg<'a>(arg: &'a str, flag: &str) -> Result<(Knob, &'a str)> {
    let (k, v) = arg
        .split_once('=')
        .ok_or_else(|| bad_input(format!("{flag} `{arg}`: write KNOB=...")))?;
    Ok((knob_named(k.trim())?, v))
}

/// One of a named value's names (`Forward`, `Hard`, ...), or the list.
fn named_value<T: clap::ValueEnum + std::fmt::Debug>(
    knob: Knob,
    item: &str,
    what: &str,
) -> Result<T> {
    T::from_str(item, false).map_err(|_| {
        let names: Vec<String> = T::value_variants()
            .iter()
            .map(|v| format!("{v:?}"))
            .collect();
        bad_input(format!(
            "{}: `{}` is not {what}; they are {}",
            knob.name(),
            crate::scene::source::shown(item),
            names.join(", ")
        ))
    })
}

/// The values a `--values` argument names (numbers, or the names of a
/// normal estimator or shadow method).
pub fn parse_values(arg: &str) -> Result<(Knob, Vec<Value>)> {
    let (knob, list) = knob_arg(arg, "--values")?;
    let mut out = Vec::new();
    for item in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        out.push(match knob.kind() {
            Kind::NormalEstimator => Value::Normal(named_value(knob, item, "an estimator")?),
            Kind::ShadowMethod => Value::Shadow(named_value(knob, item, "a method")?),
            Kind::MarchMethod => Value::Method(named_value(knob, item, "a march method")?),
            // Checked (whole numbers for counts) with the scene.
            Kind::Number | Kind::Count => Value::Number(parse_number(knob, item)?),
        });
    }
    if out.is_empty() {
        return Err(bad_input(format!("--values {arg}: the list is empty")));
    }
    Ok((knob, out))
}

/// A `--range KNOB=LOW..HIGH`: six values spaced evenly on a log scale.
pub fn parse_range(arg: &str) -> Result<(Knob, Vec<Value>)> {
    let (knob, range) = knob_arg(arg, "--range")?;
    let count = match knob.kind() {
        Kind::NormalEstimator | Kind::ShadowMethod | Kind::MarchMethod => {
            return Err(bad_input(format!(
                "{} has no range; name its values with --values",
                knob.name()
            )))
        }
        Kind::Number => false,
        Kind::Count => true,
    };
    let (lo, hi) = range
        .split_once("..")
        .ok_or_else(|| bad_input(format!("--range {arg}: write KNOB=LOW..HIGH")))?;
    let (lo, hi) = (parse_number(knob, lo)?, parse_number(knob, hi)?);
    if lo >= hi {
        return Err(bad_input(format!(
            "--range {arg}: the range is {} (LOW must be below HIGH)",
            if lo == hi { "empty" } else { "inverted" }
        )));
    }
    let mut v: Vec<f64> = (0..6)
        .map(|i| lo * (hi / lo).powf(f64::from(i) / 5.0))
        .collect();
    if count {
        v = v.iter().map(|x| x.round()).collect();
        v.dedup();
    }
    Ok((knob, v.into_iter().map(Value::Number).collect()))
}

/// The knobs a sweep runs and their values, checked against the scene: the
/// knobs named (by `--knobs`, `--values` or `--range`), or every one the
/// scene uses; each with the values given, or its defaults.
pub fn choose(
    scene: &Scene,
    knobs: &[Knob],
    values: &[String],
    range: &[String],
) -> Result<Vec<(Knob, Vec<Value>)>> {
    let mut chosen: Vec<(Knob, Vec<Value>)> = Vec::new();
    let mut explicit: Vec<Knob> = knobs.to_vec();
    for a in values {
        let (k, v) = parse_values(a)?;
        explicit.push(k);
        chosen.push((k, v));
    }
    for a in range {
        let (k, v) = parse_range(a)?;
        explicit.push(k);
        chosen.push((k, v));
    }
    for k in &explicit {
        if !k.applies(scene) {
            return Err(bad_input(format!(
                "{} changes nothing in {} (it lists no effect or node that uses it)",
                k.name(),
                scene.path.display()
            )));
        }
    }
    let names: Vec<Knob> = if explicit.is_empty() {
        Knob::ALL.into_iter().filter(|k| k.applies(scene)).collect()
    } else {
        let mut v: Vec<Knob> = Vec::new();
        for k in explicit {
            if !v.contains(&k) {
                v.push(k);
            }
        }
        v
    };
    let knobs: Vec<(Knob, Vec<Value>)> = names
        .into_iter()
        .map(|k| {
            let values = chosen
                .iter()
                .rev()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.clone())
                .unwrap_or_else(|| k.default_values(scene));
            (k, values)
        })
        .collect();
    // Every value passes the checks a scene file's value passes.
    for (k, values) in &knobs {
        for v in values {
            check_knob_value(scene, *k, v)?;
        }
    }
    Ok(knobs)
}

/// A sweep value is refused as the same value in a scene file would be
/// (and a count must be a whole number).
fn check_knob_value(scene: &crate::scene::Scene, knob: Knob, value: &Value) -> Result<()> {
    if let (Kind::Count, Value::Number(n)) = (knob.kind(), value) {
        if n.fract() != 0.0 || !n.is_finite() {
            let k = knob.name();
            return Err(bad_input(format!(
                "{k}={n}: {k} is a count; give a whole number"
            )));
        }
    }
    let applied = knob.apply(scene, *value);
    crate::scene::validate::validate(&applied.file, "", &scene.path)
        .map(|_| ())
        .map_err(|e| bad_input(format!("{}={value}: {}", knob.name(), e.message)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every knob's default values hold its most accurate value once, and
    /// a numeric one's end there, running one way to it: also for a short ray (10,
    /// whose accurate length 40 lies inside the usual range) and one
    /// bounce (accurate 3), where values once ran past it.
    #[test]
    fn default_values_end_at_the_accurate_one() {
        let seed = Scene::seed();
        let text = crate::scene::SEED_SOURCE
            .replace("max_distance: 40", "max_distance: 10")
            .replace("effects: [", "effects: [Reflections(bounces: 1), ");
        let short = Scene::from_source(&text, std::path::Path::new("short.ron")).unwrap();
        assert_eq!(short.file.march.max_distance, 10.0);
        for scene in [&seed, &short] {
            for k in Knob::ALL.into_iter().filter(|k| k.applies(scene)) {
                let values = k.default_values(scene);
                let accurate = k.accurate(scene);
                if matches!(accurate, Value::Number(_)) {
                    assert_eq!(values.last(), Some(&accurate), "{k:?}: {values:?}");
                }
                assert_eq!(
                    values.iter().filter(|v| **v == accurate).count(),
                    1,
                    "{k:?}: {values:?}"
                );
                let numbers: Vec<f64> = values.iter().map(|v| v.number()).collect();
                if matches!(values[0], Value::Number(_)) && numbers.len() > 1 {
                    let up = numbers.windows(2).all(|w| w[0] < w[1]);
                    let down = numbers.windows(2).all(|w| w[0] > w[1]);
                    assert!(up || down, "{k:?}: {numbers:?}");
                }
            }
        }
        assert_eq!(
            Knob::Distance.default_values(&short),
            [10.0, 20.0, 40.0].map(Value::Number).to_vec()
        );
        assert_eq!(
            Knob::Bounces.default_values(&short),
            [1.0, 2.0, 3.0].map(Value::Number).to_vec()
        );
    }
}
