//! Cameras and lights as functions of time.

use glam::{DVec3, Vec3};

use super::types::{Anim, Camera, CameraKey, Interpolation, Light, Motion, Node, SceneFile, V3};

/// A camera's frame at one instant: eye, unit basis, and field of view.
/// The eye is in f64: far from the origin the march is relative to it
/// (`scene::frame`), and float32 would move it by its spacing there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    pub eye: DVec3,
    pub forward: Vec3,
    pub right: Vec3,
    pub up: Vec3,
    /// tan of half the horizontal field of view.
    pub tan_half_fov: f32,
}

impl View {
    /// Looks from `eye` at `target` with world up +Y. Straight up or down,
    /// where that basis is undefined, the world's -Z serves as up.
    pub fn look_at(eye: DVec3, target: DVec3, hfov_degrees: f32) -> Self {
        let forward = (target - eye)
            .try_normalize()
            .map_or(Vec3::NEG_Z, |f| f.as_vec3());
        let right = forward
            .cross(Vec3::Y)
            .try_normalize()
            .unwrap_or_else(|| forward.cross(Vec3::NEG_Z).normalize());
        let up = right.cross(forward);
        Self {
            eye,
            forward,
            right,
            up,
            tan_half_fov: (hfov_degrees.to_radians() * 0.5).tan(),
        }
    }

    /// The view as a scene file writes it: a `LookAt` with a target 5
    /// along the view (farther far from the origin) and the view's field of view, to float32's precision
    /// (what `view --report` prints and the viewer's save writes: rounded
    /// to a few decimals, an eye close to a fine surface would move by
    /// about the hit tolerance).
    pub fn to_look_at(&self) -> Camera {
        let v3 = |p: DVec3| p.as_vec3().to_array();
        // Far from the origin the target goes farther out with the eye, so
        // that float32's rounding of the two does not turn the view (at
        // 1e6, 5 ahead would turn it by about 5 pixels).
        let ahead = (self.eye.length() * 1e-2).max(5.0);
        Camera::LookAt {
            eye: v3(self.eye),
            target: v3(self.eye + self.forward.as_dvec3() * ahead),
            fov: (2.0 * self.tan_half_fov.atan()).to_degrees(),
        }
    }

    /// The same view with another field of view.
    pub fn with_tan_half_fov(mut self, tan_half_fov: f32) -> Self {
        self.tan_half_fov = tan_half_fov;
        self
    }

    /// The pixel (x right, y down, centres at +0.5) a world point lands on
    /// in a `width` x `height` image, as the shader casts rays; `None`
    /// behind the eye.
    pub fn project(&self, point: DVec3, width: u32, height: u32) -> Option<(f32, f32)> {
        let d = (point - self.eye).as_vec3();
        let z = d.dot(self.forward);
        if z <= 0.0 {
            return None;
        }
        let u = d.dot(self.right) / z / self.tan_half_fov;
        let v = d.dot(self.up) / z / self.tan_half_fov;
        let (w, h) = (width as f32, height as f32);
        Some(((u * w + w) * 0.5, (h - v * w) * 0.5))
    }
}

/// The camera's view at time `t` (seconds).
pub fn view(camera: &Camera, t: f32) -> View {
    match camera {
        Camera::Orbit {
            target,
            distance,
            pitch,
            speed,
            phase,
            fov,
        } => {
            let yaw = f64::from(*phase) + f64::from(*speed) * f64::from(t);
            let (sy, cy) = yaw.sin_cos();
            let (sp, cp) = f64::from(*pitch).sin_cos();
            let target = d3(*target);
            let eye = target + f64::from(*distance) * DVec3::new(cp * sy, sp, cp * cy);
            View::look_at(eye, target, *fov)
        }
        Camera::LookAt { eye, target, fov } => View::look_at(d3(*eye), d3(*target), *fov),
        Camera::Path { keys, fov, looped } => {
            let (eye, target) = path(keys, t, *looped);
            View::look_at(eye, target, *fov)
        }
    }
}

/// Where time `t` falls among increasing key times (at least two): the
/// index of the key before it and the fraction of the way to the next,
/// clamped at the ends or wrapped when `looped`.
fn segment(times: &[f32], t: f32, looped: bool) -> (usize, f32) {
    let n = times.len();
    let (first, last) = (times[0], times[n - 1]);
    let t = if looped {
        first + (t - first).rem_euclid(last - first)
    } else {
        t.clamp(first, last)
    };
    let i = times.partition_point(|&k| k <= t).clamp(1, n - 1) - 1;
    let u = ((t - times[i]) / (times[i + 1] - times[i])).clamp(0.0, 1.0);
    (i, u)
}

/// Catmull-Rom through the keys' eyes and targets (clamped at the ends, or
/// wrapped when `looped`).
fn path(keys: &[CameraKey], t: f32, looped: bool) -> (DVec3, DVec3) {
    let n = keys.len();
    if n == 1 {
        return (d3(keys[0].eye), d3(keys[0].target));
    }
    let times: Vec<f32> = keys.iter().map(|k| k.time).collect();
    let (i, u) = segment(&times, t, looped);
    let at = |j: isize| -> &CameraKey {
        let j = if looped {
            j.rem_euclid(n as isize)
        } else {
            j.clamp(0, n as isize - 1)
        };
        &keys[j as usize]
    };
    let i = i as isize;
    let spline = |f: fn(&CameraKey) -> [f32; 3]| {
        catmull_rom(
            d3(f(at(i - 1))),
            d3(f(at(i))),
            d3(f(at(i + 1))),
            d3(f(at(i + 2))),
            f64::from(u),
        )
    };
    (spline(|k| k.eye), spline(|k| k.target))
}

/// A scene file's point, exactly, in f64.
pub fn d3(v: [f32; 3]) -> DVec3 {
    Vec3::from(v).as_dvec3()
}

fn catmull_rom(p0: DVec3, p1: DVec3, p2: DVec3, p3: DVec3, u: f64) -> DVec3 {
    let u2 = u * u;
    let u3 = u2 * u;
    0.5 * ((2.0 * p1)
        + (p2 - p0) * u
        + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * u2
        + (3.0 * p1 - p0 - 3.0 * p2 + p3) * u3)
}

/// A value a motion can move: a number or a vector, carried in f64 (as
/// the eye) through the motion's arithmetic.
pub trait Moves: Copy {
    fn to_d(self) -> DVec3;
    fn from_d(v: DVec3) -> Self;
}

impl Moves for f32 {
    fn to_d(self) -> DVec3 {
        DVec3::new(f64::from(self), 0.0, 0.0)
    }
    fn from_d(v: DVec3) -> Self {
        v.x as f32
    }
}

impl Moves for [f32; 3] {
    fn to_d(self) -> DVec3 {
        d3(self)
    }
    fn from_d(v: DVec3) -> Self {
        v.as_vec3().to_array()
    }
}

/// A value at time `t` (seconds).
pub fn at<T: Moves>(a: &Anim<T>, t: f32) -> T {
    match a {
        Anim::Fixed(v) => *v,
        Anim::Moving(m) => T::from_d(track(m, t)),
    }
}

/// An angle in degrees at time `t`, reduced to a turn in f64 first, so
/// that a spin stays a spin however long it has turned (float32 would lose
/// it past 1e38 degrees, and its precision long before).
pub fn angle_at(a: &Anim<f32>, t: f32) -> f32 {
    match a {
        Anim::Fixed(v) => *v,
        Anim::Moving(m) => track(m, t).x.rem_euclid(360.0) as f32,
    }
}

/// A point or direction at time `t` (in f64, as the eye).
pub fn position(a: &Anim<V3>, t: f32) -> DVec3 {
    match a {
        Anim::Fixed(v) => d3(*v),
        Anim::Moving(m) => track(m, t),
    }
}

/// A motion's value at time `t`, in f64 (a number in x).
pub fn track<T: Moves>(motion: &Motion<T>, t: f32) -> DVec3 {
    let t64 = f64::from(t);
    match motion {
        Motion::Static(p) => p.to_d(),
        Motion::Orbit {
            centre,
            radius,
            speed,
            phase,
        } => {
            let a = f64::from(*phase) + f64::from(*speed) * t64;
            d3(*centre) + f64::from(*radius) * DVec3::new(a.sin(), 0.0, a.cos())
        }
        Motion::Swing {
            centre,
            amplitude,
            rate,
            phase,
        } => centre.to_d() + amplitude.to_d() * (f64::from(*rate) * t64 + f64::from(*phase)).sin(),
        Motion::Keyframes {
            keys,
            looped,
            interpolation,
        } => {
            let n = keys.len();
            if n == 1 {
                return keys[0].1.to_d();
            }
            let times: Vec<f32> = keys.iter().map(|k| k.0).collect();
            let (i, u) = segment(&times, t, *looped);
            let u = f64::from(u);
            match interpolation {
                Interpolation::Linear => keys[i].1.to_d().lerp(keys[i + 1].1.to_d(), u),
                Interpolation::Smooth => smooth_at(keys, *looped, i, u),
            }
        }
        Motion::Drift { from, rate } => from.to_d() + rate.to_d() * t64,
    }
}

/// A smooth track's value in segment `i` (from key i to key i + 1) at
/// `u` of the way: Catmull-Rom through the keys, the neighbours wrapping
/// round a loop (its last key is its first again, so it is skipped) or
/// stopping at the ends.
fn smooth_at<T: Moves>(keys: &[(f32, T)], looped: bool, i: usize, u: f64) -> DVec3 {
    let n = keys.len();
    let closed = looped && keys[0].1.to_d() == keys[n - 1].1.to_d();
    let cycle = if closed { n - 1 } else { n } as isize;
    let at = |j: isize| -> DVec3 {
        let j = if looped {
            j.rem_euclid(cycle)
        } else {
            j.clamp(0, n as isize - 1)
        };
        keys[j as usize].1.to_d()
    };
    let i = i as isize;
    catmull_rom(at(i - 1), at(i), at(i + 1), at(i + 2), u)
}

/// The least and the most a number takes over all time (`None` for one
/// that grows without end: a drift). A smooth track's overshoot between
/// keys is found by sampling each segment finely (a cubic: its extremes
/// are within a hair of the samples), and widened by that hair.
pub fn range(a: &Anim<f32>) -> Option<(f32, f32)> {
    let m = match a {
        Anim::Fixed(v) => return Some((*v, *v)),
        Anim::Moving(m) => m,
    };
    match m {
        Motion::Static(v) => Some((*v, *v)),
        // A swing that does not swing is its one value.
        Motion::Swing {
            centre,
            amplitude,
            rate: 0.0,
            phase,
        } => {
            let v = (f64::from(*centre) + f64::from(*amplitude) * f64::from(*phase).sin()) as f32;
            Some((v, v))
        }
        Motion::Swing {
            centre, amplitude, ..
        } => Some((centre - amplitude.abs(), centre + amplitude.abs())),
        Motion::Drift { from, rate } => (*rate == 0.0).then_some((*from, *from)),
        Motion::Orbit { .. } => None,
        Motion::Keyframes {
            keys,
            interpolation,
            looped,
        } => {
            let mut lo = keys.iter().map(|k| k.1).fold(f32::INFINITY, f32::min);
            let mut hi = keys.iter().map(|k| k.1).fold(f32::NEG_INFINITY, f32::max);
            if *interpolation == Interpolation::Smooth && keys.len() > 2 {
                // Each segment sampled on its own: linear in the keys.
                for i in 0..keys.len() - 1 {
                    for s in 0..=64 {
                        let v = smooth_at(keys, *looped, i, f64::from(s) / 64.0).x as f32;
                        lo = lo.min(v);
                        hi = hi.max(v);
                    }
                }
                let hair = 1e-3 * (hi - lo);
                lo -= hair;
                hi += hair;
            }
            Some((lo, hi))
        }
    }
}

/// A vector's range, each component on its own (`None`: it drifts).
pub fn range3(a: &Anim<V3>) -> Option<(V3, V3)> {
    let mut lo = [0.0; 3];
    let mut hi = [0.0; 3];
    for c in 0..3 {
        let (l, h) = range(&component(a, c))?;
        lo[c] = l;
        hi[c] = h;
    }
    Some((lo, hi))
}

/// One component of a vector's motion, as a number's.
fn component(a: &Anim<V3>, c: usize) -> Anim<f32> {
    let m = match a {
        Anim::Fixed(v) => return Anim::Fixed(v[c]),
        Anim::Moving(m) => m,
    };
    Anim::Moving(match m {
        Motion::Static(v) => Motion::Static(v[c]),
        Motion::Orbit { .. } => {
            return Anim::Moving(Motion::Orbit {
                centre: [0.0; 3],
                radius: 0.0,
                speed: 0.0,
                phase: 0.0,
            })
        }
        Motion::Swing {
            centre,
            amplitude,
            rate,
            phase,
        } => Motion::Swing {
            centre: centre[c],
            amplitude: amplitude[c],
            rate: *rate,
            phase: *phase,
        },
        Motion::Keyframes {
            keys,
            looped,
            interpolation,
        } => Motion::Keyframes {
            keys: keys.iter().map(|(t, v)| (*t, v[c])).collect(),
            looped: *looped,
            interpolation: *interpolation,
        },
        Motion::Drift { from, rate } => Motion::Drift {
            from: from[c],
            rate: rate[c],
        },
    })
}

/// An orbit's range: its centre give or take its radius in X and Z.
pub fn orbit_range(a: &Anim<V3>) -> Option<(V3, V3)> {
    if let Anim::Moving(Motion::Orbit { centre, radius, .. }) = a {
        let r = radius.abs();
        return Some((
            [centre[0] - r, centre[1], centre[2] - r],
            [centre[0] + r, centre[1], centre[2] + r],
        ));
    }
    range3(a)
}

/// One moving value of the tree, numbers and vectors alike.
#[derive(Clone, Copy, Debug)]
pub enum AnimRef<'a> {
    Number(&'a Anim<f32>),
    Vector(&'a Anim<V3>),
}

impl AnimRef<'_> {
    pub fn moves(&self) -> bool {
        match self {
            AnimRef::Number(a) => a.moves(),
            AnimRef::Vector(a) => a.moves(),
        }
    }

    fn repeats(&self, what: &str) -> Repeats {
        match self {
            AnimRef::Number(Anim::Moving(m)) => motion_repeats(m, what),
            AnimRef::Vector(Anim::Moving(m)) => motion_repeats(m, what),
            _ => Repeats::Still,
        }
    }
}

/// The values of a node that may move, in a fixed order (the order of
/// their uniform slots, `codegen::motion_slots`).
pub fn node_anims(node: &Node) -> Vec<AnimRef<'_>> {
    match node {
        Node::Translate { by, .. } | Node::Stretch { by, .. } => vec![AnimRef::Vector(by)],
        Node::Rotate { degrees: a, .. }
        | Node::Scale { factor: a, .. }
        | Node::Twist { rate: a, .. }
        | Node::Bend { rate: a, .. }
        | Node::SmoothUnion { radius: a, .. }
        | Node::SmoothIntersection { radius: a, .. }
        | Node::SmoothSubtraction { radius: a, .. }
        | Node::Blend { amount: a, .. } => vec![AnimRef::Number(a)],
        _ => vec![],
    }
}

/// Whether anything of the node moves.
pub fn node_moves(node: &Node) -> bool {
    node_anims(node).iter().any(AnimRef::moves)
}

/// How many uniform slots (four floats each) a node's moving values take:
/// none where nothing of it moves, a rotation's matrix three, the rest one.
pub fn slot_count(node: &Node) -> usize {
    match node {
        _ if !node_moves(node) => 0,
        Node::Rotate { .. } => 3,
        _ => 1,
    }
}

/// The first slot of each node that has some, in pre-order (the code
/// generator's addresses of `P.motion`; `slot_values` fills them).
pub fn slots(root: &Node) -> std::collections::HashMap<*const Node, usize> {
    let mut map = std::collections::HashMap::new();
    let mut next = 0;
    root.walk(&mut |n| {
        let c = slot_count(n);
        if c > 0 {
            map.insert(n as *const Node, next);
            next += c;
        }
    });
    map
}

/// What the moving nodes' slots hold at time `t`, in the order of
/// `slots`: a translation or stretch its vector (a stretch's least factor
/// in w), a rotation the columns of its inverse matrix, a twist or bend
/// its rate in radians, its reach and its stretch, the rest their number.
pub fn slot_values(root: &Node, t: f32) -> Vec<[f32; 4]> {
    let mut out = Vec::new();
    root.walk(&mut |n| {
        if slot_count(n) == 0 {
            return;
        }
        let one = |x: f32| [x, 0.0, 0.0, 0.0];
        match n {
            Node::Translate { by, .. } => {
                let v = at(by, t);
                out.push([v[0], v[1], v[2], 0.0]);
            }
            Node::Stretch { by, .. } => {
                let v = at(by, t);
                out.push([v[0], v[1], v[2], v[0].min(v[1]).min(v[2])]);
            }
            Node::Rotate { axis, degrees, .. } => {
                let m = super::frame::rotation(*axis, angle_at(degrees, t));
                for c in [m.x_axis, m.y_axis, m.z_axis] {
                    out.push(c.extend(0.0).to_array());
                }
            }
            Node::Twist { rate, .. } | Node::Bend { rate, .. } => {
                let r = at(rate, t);
                let (reach, stretch) = super::lipschitz::turn_at(n, r).unwrap_or((0.0, 1.0));
                out.push([r.to_radians(), reach, stretch, 0.0]);
            }
            Node::Scale { factor: a, .. }
            | Node::SmoothUnion { radius: a, .. }
            | Node::SmoothIntersection { radius: a, .. }
            | Node::SmoothSubtraction { radius: a, .. }
            | Node::Blend { amount: a, .. } => out.push(one(at(a, t))),
            _ => unreachable!("slot_count gives only these slots"),
        }
    });
    out
}

/// Whether the scene's tree or materials move (the camera and lights aside).
pub fn tree_moves(file: &SceneFile) -> bool {
    file.root.any(&mut node_moves)
        || file.defs.values().any(|d| d.clone().any(&mut node_moves))
        || file
            .materials
            .values()
            .any(|m| m.color.moves() || m.emission.moves())
}

/// Whether a scene file's picture changes with time: its camera, a light,
/// a shape or a material moves (`Scene::moves` adds `Glsl` files that read
/// the time).
pub fn moves(file: &SceneFile) -> bool {
    !matches!(camera_repeats(&file.camera), Repeats::Still)
        || file.lights.iter().any(|l| light_motion(l).moves())
        || tree_moves(file)
}

fn light_motion(l: &Light) -> AnimRef<'_> {
    let (Light::Point { position: m, .. } | Light::Directional { direction: m, .. }) = l;
    AnimRef::Vector(m)
}

impl SceneFile {
    /// The scene at time `t`: every moving value of its tree and materials
    /// replaced by its value then (what the host's bounds, regions and
    /// marching frame are computed from, frame by frame).
    pub fn at(&self, t: f32) -> SceneFile {
        let mut s = self.clone();
        s.root.walk_mut(&mut |n| still(n, t));
        for d in s.defs.values_mut() {
            d.walk_mut(&mut |n| still(n, t));
        }
        for m in s.materials.values_mut() {
            m.color = Anim::Fixed(at(&m.color, t));
            m.emission = Anim::Fixed(at(&m.emission, t));
        }
        s
    }
}

fn still(node: &mut Node, t: f32) {
    let fix3 = |a: &mut Anim<V3>| *a = Anim::Fixed(at(a, t));
    let fix = |a: &mut Anim<f32>| *a = Anim::Fixed(at(a, t));
    match node {
        Node::Translate { by, .. } | Node::Stretch { by, .. } => fix3(by),
        Node::Rotate { degrees, .. } => *degrees = Anim::Fixed(angle_at(degrees, t)),
        Node::Scale { factor: a, .. }
        | Node::Twist { rate: a, .. }
        | Node::Bend { rate: a, .. }
        | Node::SmoothUnion { radius: a, .. }
        | Node::SmoothIntersection { radius: a, .. }
        | Node::SmoothSubtraction { radius: a, .. }
        | Node::Blend { amount: a, .. } => fix(a),
        _ => {}
    }
}

/// What repeats in time: a motion's period in seconds, `Still` for one
/// that never moves, or `Never` (with what it is) for one that moves and
/// does not come back.
#[derive(Clone, Debug, PartialEq)]
enum Repeats {
    Still,
    Every(f64),
    Never(String),
}

fn turn(speed: f32) -> Repeats {
    if speed == 0.0 {
        Repeats::Still
    } else {
        Repeats::Every(std::f64::consts::TAU / f64::from(speed).abs())
    }
}

/// Keys over times: looped, their span; clamped, still only with one key.
fn keyed(times: &[f32], looped: bool, what: &str) -> Repeats {
    match times {
        [] | [_] => Repeats::Still,
        [first, .., last] if looped => Repeats::Every(f64::from(*last) - f64::from(*first)),
        _ => Repeats::Never(format!("{what} stops at its last key (it is not `looped`)")),
    }
}

fn camera_repeats(camera: &Camera) -> Repeats {
    match camera {
        Camera::Orbit { speed, .. } => turn(*speed),
        Camera::LookAt { .. } => Repeats::Still,
        Camera::Path { keys, looped, .. } => {
            let times: Vec<f32> = keys.iter().map(|k| k.time).collect();
            keyed(&times, *looped, "the camera's path")
        }
    }
}

fn motion_repeats<T: Moves>(motion: &Motion<T>, what: &str) -> Repeats {
    match motion {
        Motion::Static(_) => Repeats::Still,
        Motion::Orbit { speed, .. } => turn(*speed),
        Motion::Swing { rate, .. } => turn(*rate),
        Motion::Keyframes { keys, looped, .. } => {
            let times: Vec<f32> = keys.iter().map(|k| k.0).collect();
            keyed(&times, *looped, what)
        }
        Motion::Drift { rate, .. } => {
            if rate.to_d() == DVec3::ZERO {
                Repeats::Still
            } else {
                Repeats::Never(format!("{what} drifts (a `Drift` never comes back)"))
            }
        }
    }
}

/// A loop is one that closes within this many turns of the scene's
/// slowest motion: past it, the motions line up only after a time that
/// no one asking for a loop means (1 s and pi s: 113 pi s).
pub const LOOP_TURNS: u32 = 8;

/// Why a scene has no loop to render.
#[derive(Clone, Debug, PartialEq)]
pub enum NoLoop {
    /// Nothing moves.
    Still,
    /// A motion that does not come back (what it is).
    Stops(String),
    /// Periods that do not line up within `LOOP_TURNS` turns of the
    /// longest: each (what, seconds), and when they do line up, if they
    /// do within 1000 turns.
    Long {
        periods: Vec<(String, f64)>,
        common: Option<f64>,
    },
}

impl NoLoop {
    /// The reason in words, with the frames a loop would take at `fps`.
    pub fn describe(&self, fps: f64) -> String {
        match self {
            NoLoop::Still => "nothing in the scene moves, so it has no period".into(),
            NoLoop::Stops(why) => why.clone(),
            NoLoop::Long { periods, common } => {
                let list: Vec<String> = periods
                    .iter()
                    .map(|(what, p)| format!("{what} every {p:.4} s"))
                    .collect();
                let when = match common {
                    Some(c) => format!(
                        "they line up only after {c:.3} s, {} frames at {fps} fps",
                        (c * fps).round()
                    ),
                    None => "they do not line up within 1000 turns of the longest".into(),
                };
                format!(
                    "its motions do not line up within {LOOP_TURNS} turns of the slowest ({}): {when}",
                    list.join(", ")
                )
            }
        }
    }
}

/// The scene's period: the shortest time after which its camera, every
/// light, every moving value of its tree and materials are where they were
/// (the least common multiple of their periods, to a part in 10^5), where
/// that is within `LOOP_TURNS` turns of the longest. `Err` says why there
/// is none.
pub fn period(file: &SceneFile) -> Result<f64, NoLoop> {
    let mut all = vec![("the camera".to_string(), camera_repeats(&file.camera))];
    for (i, light) in file.lights.iter().enumerate() {
        let what = format!("light {i}");
        all.push((what.clone(), light_motion(light).repeats(&what)));
    }
    let mut shapes = Vec::new();
    file.root.walk(&mut |n| {
        for a in node_anims(n) {
            if a.moves() {
                let what = format!("a {}", n.name());
                shapes.push((what.clone(), a.repeats(&what)));
            }
        }
    });
    all.extend(shapes);
    for (name, m) in &file.materials {
        let what = format!("material `{}`", super::source::shown(name));
        for a in [AnimRef::Vector(&m.color), AnimRef::Number(&m.emission)] {
            all.push((what.clone(), a.repeats(&what)));
        }
    }
    let mut periods: Vec<(String, f64)> = Vec::new();
    for (what, r) in all {
        match r {
            Repeats::Still => {}
            Repeats::Every(p) => {
                if !periods.iter().any(|(_, q)| (q - p).abs() <= 1e-9 * p) {
                    periods.push((what, p));
                }
            }
            Repeats::Never(why) => return Err(NoLoop::Stops(why)),
        }
    }
    let Some(longest) = periods.iter().map(|p| p.1).max_by(f64::total_cmp) else {
        return Err(NoLoop::Still);
    };
    let common = (1..=1000u32).map(|k| longest * f64::from(k)).find(|t| {
        periods.iter().all(|(_, p)| {
            let n = t / p;
            (n - n.round()).abs() <= 1e-4
        })
    });
    match common {
        Some(t) if t <= longest * f64::from(LOOP_TURNS) * (1.0 + 1e-9) => Ok(t),
        common => Err(NoLoop::Long { periods, common }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The seed's camera, which is the default one.
    fn seed_camera() -> Camera {
        Camera::default()
    }

    #[test]
    fn orbit_keeps_its_distance_and_pitch() {
        for t in [0.0, 1.0, 7.3] {
            let v = view(&seed_camera(), t);
            assert!((v.eye.length() - 9.0).abs() < 1e-4);
            // Looking at the origin from above: forward points down by the pitch.
            assert!((v.forward.y + 0.5f32.sin()).abs() < 1e-5);
            assert!(v.right.dot(v.forward).abs() < 1e-5 && v.up.dot(v.forward).abs() < 1e-5);
            assert!(v.up.y > 0.0);
        }
        // 90 degrees horizontally: tan(45) = 1.
        assert!((view(&seed_camera(), 0.0).tan_half_fov - 1.0).abs() < 1e-6);
    }

    #[test]
    fn the_target_projects_to_the_image_centre() {
        let v = view(&seed_camera(), 1.0);
        let (x, y) = v.project(DVec3::ZERO, 640, 360).unwrap();
        assert!((x - 320.0).abs() < 1e-3 && (y - 180.0).abs() < 1e-3);
        // 90 degrees across: a point at 45 degrees right of the axis is on the edge.
        let edge = v.eye + (v.forward + v.right).as_dvec3();
        let (x, _) = v.project(edge, 640, 360).unwrap();
        assert!((x - 640.0).abs() < 1e-2);
        assert!(v.project(v.eye - v.forward.as_dvec3(), 640, 360).is_none());
    }

    #[test]
    fn swing_and_keyframes() {
        let swing = Anim::Moving(Motion::Swing {
            centre: [0.0, 10.0, 0.0],
            amplitude: [5.0, 0.0, 0.0],
            rate: 5.0,
            phase: 0.0,
        });
        assert_eq!(position(&swing, 0.0), DVec3::new(0.0, 10.0, 0.0));
        assert!((position(&swing, 1.0).x - 5.0 * 5.0f64.sin()).abs() < 1e-5);
        let keys = Anim::Moving(Motion::Keyframes {
            keys: vec![(0.0, [0.0; 3]), (2.0, [2.0, 0.0, 0.0])],
            looped: false,
            interpolation: Interpolation::Linear,
        });
        assert_eq!(position(&keys, 1.0), DVec3::new(1.0, 0.0, 0.0));
        assert_eq!(position(&keys, 5.0), DVec3::new(2.0, 0.0, 0.0));
    }

    #[test]
    fn a_path_passes_through_its_keys() {
        let key = |time: f32, x: f32| CameraKey {
            time,
            eye: [x, 1.0, 5.0],
            target: [0.0; 3],
        };
        let cam = Camera::Path {
            keys: vec![key(0.0, -2.0), key(1.0, 0.0), key(2.0, 3.0), key(3.0, 4.0)],
            fov: 60.0,
            looped: false,
        };
        for (t, x) in [(0.0, -2.0), (1.0, 0.0), (2.0, 3.0), (3.0, 4.0)] {
            assert!((view(&cam, t).eye.x - x).abs() < 1e-5, "t = {t}");
        }
        let mid = view(&cam, 1.5).eye.x;
        assert!(mid > 0.0 && mid < 3.0);
    }

    #[test]
    fn the_seed_repeats_every_four_pi_seconds() {
        let seed = crate::Scene::seed().file;
        let t = period(&seed).unwrap();
        assert!((t - 4.0 * std::f64::consts::PI).abs() < 1e-9, "{t}");
        // Same pictures a period apart.
        assert!(
            (view(&seed.camera, 0.3).eye - view(&seed.camera, 0.3 + t as f32).eye).length() < 1e-4
        );
    }

    #[test]
    fn scenes_without_a_period_say_why() {
        let mut file = crate::Scene::seed().file;
        file.lights = vec![Light::Point {
            position: Anim::Moving(Motion::Orbit {
                centre: [0.0; 3],
                radius: 1.0,
                speed: 1.0,
                phase: 0.0,
            }),
            color: [1.0; 3],
            intensity: 1.0,
        }];
        // Orbit 0.5 rad/s (4 pi s) and 1 rad/s (2 pi s): 4 pi.
        assert!((period(&file).unwrap() - 4.0 * std::f64::consts::PI).abs() < 1e-9);
        file.camera = Camera::LookAt {
            eye: [0.0, 0.0, 5.0],
            target: [0.0; 3],
            fov: 60.0,
        };
        assert!((period(&file).unwrap() - std::f64::consts::TAU).abs() < 1e-9);
        file.lights[0] = Light::Point {
            position: Anim::Moving(Motion::Keyframes {
                keys: vec![(0.0, [0.0; 3]), (3.0, [1.0; 3])],
                looped: true,
                interpolation: Interpolation::Linear,
            }),
            color: [1.0; 3],
            intensity: 1.0,
        };
        assert_eq!(period(&file).unwrap(), 3.0);
        file.camera = crate::Scene::seed().file.camera;
        // 4 pi s and 3 s do not line up.
        let err = period(&file).unwrap_err().describe(30.0);
        assert!(err.contains("do not line up within 8 turns"), "{err}");
        file.lights[0] = Light::Point {
            position: Anim::Moving(Motion::Keyframes {
                keys: vec![(0.0, [0.0; 3]), (3.0, [1.0; 3])],
                looped: false,
                interpolation: Interpolation::Linear,
            }),
            color: [1.0; 3],
            intensity: 1.0,
        };
        assert!(period(&file)
            .unwrap_err()
            .describe(30.0)
            .contains("light 0 stops"));
        file.lights.clear();
        file.camera = Camera::LookAt {
            eye: [0.0, 0.0, 5.0],
            target: [0.0; 3],
            fov: 60.0,
        };
        assert_eq!(period(&file).unwrap_err(), NoLoop::Still);
    }

    fn scene(text: &str) -> crate::Scene {
        crate::Scene::from_source(text, std::path::Path::new("test.ron")).unwrap()
    }

    fn refused(text: &str) -> String {
        crate::Scene::from_source(text, std::path::Path::new("test.ron"))
            .unwrap_err()
            .to_string()
    }

    const STILL_CAMERA: &str = "camera: LookAt(eye: (0, 1, 5), target: (0, 0, 0)),";

    #[test]
    fn every_transform_takes_a_value_or_a_motion() {
        let s = scene(&format!(
            "({STILL_CAMERA} lights: [Point(position: (1, 5, 2)), Point(position: Static((0, 9, 0)))],
             materials: {{\"m\": (color: Swing(centre: (0.5, 0.5, 0.5), amplitude: (0.4, 0, 0), rate: 1),
                                  emission: Keyframes(keys: [(0, 0), (1, 0.5)], looped: true))}},
             root: Union([
               Translate(by: Swing(centre: (0, 1, 0), amplitude: (0, 0.5, 0), rate: 2), of: Sphere(radius: 1)),
               Rotate(axis: (0, 1, 0), degrees: Drift(rate: 90), of: Box(size: (1, 1, 1))),
               Scale(factor: Swing(centre: 1, amplitude: 0.5, rate: 3), of: Sphere(radius: 1)),
               Stretch(by: Keyframes(keys: [(0, (1, 1, 1)), (1, (1.5, 0.5, 1))], interpolation: Smooth), of: Sphere(radius: 1)),
               Twist(rate: Swing(centre: 0, amplitude: 20, rate: 1), of: Box(size: (0.5, 1, 0.5))),
               SmoothUnion(radius: Swing(centre: 0.3, amplitude: 0.2, rate: 1), of: [Sphere(radius: 1), Translate(by: Orbit(centre: (0, 0, 0), radius: 2, speed: 1), of: Sphere(radius: 0.5))]),
               Blend(amount: Swing(centre: 0.5, amplitude: 0.5, rate: 1), a: Sphere(radius: 1), b: Box(size: (1, 1, 1))),
               Material(name: \"m\", of: Sphere(radius: 0.2)),
               Translate(by: (3, 0, 0), of: Sphere(radius: 0.5)),
             ]))"
        ));
        assert!(tree_moves(&s.file) && s.moves());
        // A rotation takes three slots, the other moving nodes one; the
        // still translation none.
        assert_eq!(
            slot_values(&s.file.root, 0.0).len(),
            3 + 1 + 1 + 1 + 1 + 1 + 1 + 1
        );
        let still = s.file.at(0.25);
        assert!(!tree_moves(&still));
        let Node::Union(v) = &still.root else {
            panic!()
        };
        let Node::Translate { by, .. } = &v[0] else {
            panic!()
        };
        assert_eq!(by, &Anim::Fixed([0.0, 1.0 + 0.5 * 0.5f32.sin(), 0.0]));
        let Node::Rotate { degrees, .. } = &v[1] else {
            panic!()
        };
        assert_eq!(degrees, &Anim::Fixed(22.5));
        assert_eq!(at(&still.materials["m"].emission, 0.0), 0.125);
    }

    #[test]
    fn ranges_bound_every_time() {
        let swing = Anim::Moving(Motion::Swing {
            centre: 1.0,
            amplitude: -0.5,
            rate: 3.0,
            phase: 0.0,
        });
        assert_eq!(range(&swing), Some((0.5, 1.5)));
        assert_eq!(
            range(&Anim::Moving(Motion::Drift {
                from: 0.0,
                rate: 1.0
            })),
            None
        );
        // A smooth track overshoots its keys a little; the range holds it.
        let keys = Anim::Moving(Motion::Keyframes {
            keys: vec![(0.0, 0.0), (1.0, 1.0), (2.0, 1.0), (3.0, 0.0)],
            looped: false,
            interpolation: Interpolation::Smooth,
        });
        let (lo, hi) = range(&keys).unwrap();
        for k in 0..=300 {
            let v = at(&keys, k as f32 / 100.0);
            assert!(v >= lo && v <= hi, "{v} outside {lo}..{hi}");
        }
        assert!(hi > 1.0, "the overshoot is in the range: {hi}");
    }

    #[test]
    fn a_closed_smooth_loop_has_no_corner_where_it_wraps() {
        let keys = Anim::Moving(Motion::Keyframes {
            keys: vec![(0.0, 0.0), (1.0, 1.0), (2.0, 0.0), (3.0, -1.0), (4.0, 0.0)],
            looped: true,
            interpolation: Interpolation::Smooth,
        });
        // The slope just before the wrap is the slope just after it.
        let slope = |t: f32| (at(&keys, t + 1e-3) - at(&keys, t - 1e-3)) / 2e-3;
        assert!(
            (slope(3.999) - slope(4.001)).abs() < 1e-2,
            "{} {}",
            slope(3.999),
            slope(4.001)
        );
        assert!((at(&keys, 5.0) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn what_cannot_move_is_refused_with_the_reason() {
        let e = refused(&format!(
            "({STILL_CAMERA} root: Repeat(period: (4, 0, 4), of: Translate(by: Swing(centre: (0, 0, 0), amplitude: (1, 0, 0), rate: 1), of: Sphere(radius: 1))))"
        ));
        assert!(
            e.contains("nothing may move inside a Repeat") && e.contains("test.ron:1:"),
            "{e}"
        );
        let e = refused(&format!(
            "({STILL_CAMERA} root: Polar(count: 6, of: Translate(by: Swing(centre: (2, 0, 0), amplitude: (1, 0, 0), rate: 1), of: Sphere(radius: 0.5))))"
        ));
        assert!(e.contains("nothing may move inside a Polar"), "{e}");
        // A misspelt name with a letter past ASCII is an error, not a panic.
        let e = refused(&format!("({STILL_CAMERA} root: Sphére(radius: 1))"));
        assert!(e.contains("did you mean `Sphere`"), "{e}");
        let e = refused(&format!(
            "({STILL_CAMERA} effects: [AntiAliasing(samples: 16), DepthOfField(aperture: 0.1, focus: 5, samples: 8), MotionBlur(shutter: 0.1, samples: 4)], root: Sphere(radius: 1))"
        ));
        assert!(
            e.contains("take 512 samples a pixel together") && e.contains("more than 256"),
            "{e}"
        );
        let e = refused(&format!(
            "({STILL_CAMERA} root: Scale(factor: Drift(from: 1, rate: -0.1), of: Sphere(radius: 1)))"
        ));
        assert!(e.contains("factor drifts without end"), "{e}");
        let e = refused(&format!(
            "({STILL_CAMERA} root: Scale(factor: Swing(centre: 1, amplitude: 1.5, rate: 1), of: Sphere(radius: 1)))"
        ));
        assert!(
            e.contains("factor must be a positive number, not -0.5"),
            "{e}"
        );
        let e = refused(&format!(
            "({STILL_CAMERA} root: Rotate(axis: (0, 1, 0), degrees: Orbit(centre: (0, 0, 0), radius: 1, speed: 1), of: Sphere(radius: 1)))"
        ));
        assert!(e.contains("an Orbit moves a point"), "{e}");
        let e = refused(&format!(
            "({STILL_CAMERA} root: Translate(by: Keyframes(keys: [(1, (0, 0, 0)), (0, (1, 0, 0))]), of: Sphere(radius: 1)))"
        ));
        assert!(e.contains("key times must increase"), "{e}");
        // A wrong form says what the field takes, with examples.
        let e = refused(&format!(
            "({STILL_CAMERA} root: Translate(by: Swing(centre: (0, 0, 0), amplitud: (1, 0, 0), rate: 1), of: Sphere(radius: 1)))"
        ));
        assert!(
            e.contains("`by` takes a vector `(x, y, z)` or a motion of one")
                && e.contains("`amplitud`"),
            "{e}"
        );
        let e = refused(&format!(
            "({STILL_CAMERA} root: Rotate(axis: (0, 1, 0), degrees: \"fast\", of: Sphere(radius: 1)))"
        ));
        assert!(
            e.contains("`degrees` takes a number or a motion of one"),
            "{e}"
        );
    }

    #[test]
    fn a_loop_closes_within_a_few_turns_or_is_refused_with_its_length() {
        let with = |root: &str| scene(&format!("({STILL_CAMERA} lights: [], root: {root})")).file;
        let keys_1s = "Translate(by: Keyframes(keys: [(0, (0, 0, 0)), (1, (1, 0, 0))], looped: true), of: Sphere(radius: 1))";
        // 1 s and a swing of rate 5 (2 pi / 5 s): no loop, said with why.
        let f = with(&format!(
            "Union([{keys_1s}, Rotate(axis: (0, 1, 0), degrees: Swing(centre: 0, amplitude: 9, rate: 5), of: Box(size: (1, 1, 1)))])"
        ));
        let e = period(&f).unwrap_err().describe(25.0);
        assert!(
            e.contains("every 1.0000 s") && e.contains("every 1.2566 s"),
            "{e}"
        );
        // 1 s and pi s line up only after 113 pi s: refused, with the frames.
        let f = with(&format!(
            "Union([{keys_1s}, Rotate(axis: (0, 1, 0), degrees: Swing(centre: 0, amplitude: 9, rate: 2), of: Box(size: (1, 1, 1)))])"
        ));
        let e = period(&f).unwrap_err().describe(1.0);
        assert!(
            e.contains("they line up only after 355.") && e.contains("frames at 1 fps"),
            "{e}"
        );
        // A spin never comes back.
        let f = with("Rotate(axis: (0, 1, 0), degrees: Drift(rate: 90), of: Box(size: (1, 1, 1)))");
        assert!(period(&f).unwrap_err().describe(30.0).contains("drifts"));
        // The pendulum wave: 4 s, four turns of its slowest pendulum.
        let wave = crate::Scene::load(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenes/pendulums.ron"
        )))
        .unwrap();
        assert!((period(&wave.file).unwrap() - 4.0).abs() < 1e-4);
        let bounce = crate::Scene::load(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenes/bounce.ron"
        )))
        .unwrap();
        assert_eq!(period(&bounce.file).unwrap(), 1.0);
    }

    /// docs/clips.md says what the seed's motions take: checked here.
    #[test]
    fn the_docs_say_the_seeds_periods() {
        let seed = crate::Scene::seed().file;
        assert!((period(&seed).unwrap() - 4.0 * std::f64::consts::PI).abs() < 1e-9);
        let Light::Point { position, .. } = &seed.lights[0] else {
            panic!()
        };
        let light = AnimRef::Vector(position).repeats("light");
        assert_eq!(light, Repeats::Every(std::f64::consts::TAU / 5.0));
        let doc = include_str!("../../../docs/clips.md");
        assert!(
            doc.contains("orbit takes 4 pi s and its\n  light 2 pi / 5 s"),
            "docs/clips.md"
        );
    }
}
