//! Cameras and lights as functions of time.

use glam::{DVec3, Vec3};

use super::types::{Camera, CameraKey, Light, Motion};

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

/// A point or direction at time `t` (in f64, as the eye).
pub fn position(motion: &Motion, t: f32) -> DVec3 {
    let t = f64::from(t);
    match motion {
        Motion::Static(p) => d3(*p),
        Motion::Orbit {
            centre,
            radius,
            speed,
            phase,
        } => {
            let a = f64::from(*phase) + f64::from(*speed) * t;
            d3(*centre) + f64::from(*radius) * DVec3::new(a.sin(), 0.0, a.cos())
        }
        Motion::Swing {
            centre,
            amplitude,
            rate,
        } => d3(*centre) + d3(*amplitude) * (f64::from(*rate) * t).sin(),
        Motion::Keyframes { keys, looped } => {
            let n = keys.len();
            if n == 1 {
                return d3(keys[0].1);
            }
            let times: Vec<f32> = keys.iter().map(|k| k.0).collect();
            let (i, u) = segment(&times, t as f32, *looped);
            d3(keys[i].1).lerp(d3(keys[i + 1].1), f64::from(u))
        }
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

fn motion_repeats(motion: &Motion, what: &str) -> Repeats {
    match motion {
        Motion::Static(_) => Repeats::Still,
        Motion::Orbit { speed, .. } => turn(*speed),
        Motion::Swing { rate, .. } => turn(*rate),
        Motion::Keyframes { keys, looped } => {
            let times: Vec<f32> = keys.iter().map(|k| k.0).collect();
            keyed(&times, *looped, what)
        }
    }
}

/// The scene's period: the shortest time after which its camera and every
/// light are where they were (the least common multiple of their periods,
/// found among the first thousand multiples of the longest, to a part in
/// 10^5). `Err` says why there is none: nothing moves, a motion that stops,
/// or periods with no common multiple in reach (say 1 s and pi s).
pub fn period(file: &super::types::SceneFile) -> Result<f64, String> {
    let mut all = vec![("the camera".to_string(), camera_repeats(&file.camera))];
    for (i, light) in file.lights.iter().enumerate() {
        let (Light::Point { position: m, .. } | Light::Directional { direction: m, .. }) = light;
        let what = format!("light {i}");
        all.push((what.clone(), motion_repeats(m, &what)));
    }
    let mut periods = Vec::new();
    for (what, r) in &all {
        match r {
            Repeats::Still => {}
            Repeats::Every(p) => periods.push((what.as_str(), *p)),
            Repeats::Never(why) => return Err(why.clone()),
        }
    }
    let Some(&(_, longest)) = periods.iter().max_by(|a, b| a.1.total_cmp(&b.1)) else {
        return Err("nothing in the scene moves, so it has no period".into());
    };
    for k in 1..=1000u32 {
        let t = longest * f64::from(k);
        let fits = periods.iter().all(|&(_, p)| {
            let n = t / p;
            (n - n.round()).abs() <= 1e-4
        });
        if fits {
            return Ok(t);
        }
    }
    let list: Vec<String> = periods
        .iter()
        .map(|(what, p)| format!("{what} every {p:.4} s"))
        .collect();
    Err(format!(
        "its motions have no common period within 1000 turns of the longest ({})",
        list.join(", ")
    ))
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
        let swing = Motion::Swing {
            centre: [0.0, 10.0, 0.0],
            amplitude: [5.0, 0.0, 0.0],
            rate: 5.0,
        };
        assert_eq!(position(&swing, 0.0), DVec3::new(0.0, 10.0, 0.0));
        assert!((position(&swing, 1.0).x - 5.0 * 5.0f64.sin()).abs() < 1e-5);
        let keys = Motion::Keyframes {
            keys: vec![(0.0, [0.0; 3]), (2.0, [2.0, 0.0, 0.0])],
            looped: false,
        };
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
            position: Motion::Orbit {
                centre: [0.0; 3],
                radius: 1.0,
                speed: 1.0,
                phase: 0.0,
            },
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
            position: Motion::Keyframes {
                keys: vec![(0.0, [0.0; 3]), (3.0, [1.0; 3])],
                looped: true,
            },
            color: [1.0; 3],
            intensity: 1.0,
        };
        assert_eq!(period(&file).unwrap(), 3.0);
        file.camera = crate::Scene::seed().file.camera;
        let err = period(&file).unwrap_err();
        assert!(err.contains("no common period"), "{err}");
        file.lights[0] = Light::Point {
            position: Motion::Keyframes {
                keys: vec![(0.0, [0.0; 3]), (3.0, [1.0; 3])],
                looped: false,
            },
            color: [1.0; 3],
            intensity: 1.0,
        };
        assert!(period(&file).unwrap_err().contains("light 0 stops"));
        file.lights.clear();
        file.camera = Camera::LookAt {
            eye: [0.0, 0.0, 5.0],
            target: [0.0; 3],
            fov: 60.0,
        };
        assert!(period(&file).unwrap_err().contains("nothing"));
    }
}
