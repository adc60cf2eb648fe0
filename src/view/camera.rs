//! The viewer's cameras: the scene's own, a free-flying one, and one that
//! orbits a target under the mouse.

use glam::{DVec3, Vec3};

use crate::scene::motion::View;

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Mode {
    /// The scene file's camera, moving with time.
    Scene,
    /// WASD to move, Q/E down and up, drag to look, scroll for speed.
    Fly,
    /// Drag to turn around the target, scroll to come closer.
    Orbit,
}

#[derive(Clone, Debug)]
pub struct Camera {
    pub mode: Mode,
    pub eye: DVec3,
    /// Radians about Y (0 looks along -Z) and above the horizontal.
    pub yaw: f32,
    pub pitch: f32,
    pub target: DVec3,
    pub distance: f32,
    /// Fly speed in units per second.
    pub speed: f32,
    pub tan_half_fov: f32,
}

impl Camera {
    pub fn new() -> Self {
        Self {
            mode: Mode::Scene,
            eye: DVec3::new(0.0, 0.0, 5.0),
            yaw: 0.0,
            pitch: 0.0,
            target: DVec3::ZERO,
            distance: 5.0,
            speed: 3.0,
            tan_half_fov: 1.0,
        }
    }

    /// Takes over from the scene's view, so switching modes does not jump.
    pub fn take_over(&mut self, mode: Mode, from: &View) {
        self.mode = mode;
        self.eye = from.eye;
        self.yaw = from.forward.x.atan2(-from.forward.z);
        self.pitch = from.forward.y.clamp(-1.0, 1.0).asin();
        self.tan_half_fov = from.tan_half_fov;
        if mode == Mode::Orbit {
            // Orbit the point the scene camera looks at, at its distance.
            self.distance = (from.eye.length() as f32).max(1.0);
            self.target = from.eye + (from.forward * self.distance).as_dvec3();
        }
    }

    fn forward(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        Vec3::new(sy * cp, sp, -cy * cp)
    }

    /// The view for this frame, or the scene's in scene mode.
    pub fn view(&self, scene_view: View) -> View {
        match self.mode {
            Mode::Scene => scene_view,
            Mode::Fly => View::look_at(self.eye, self.eye + self.forward().as_dvec3(), 0.0)
                .with_tan_half_fov(self.tan_half_fov),
            Mode::Orbit => {
                let eye = self.target - (self.forward() * self.distance).as_dvec3();
                View::look_at(eye, self.target, 0.0).with_tan_half_fov(self.tan_half_fov)
            }
        }
    }

    /// Mouse drag by (dx, dy) pixels.
    pub fn look(&mut self, dx: f32, dy: f32) {
        let k = 0.004;
        self.yaw += dx * k;
        self.pitch = (self.pitch - dy * k).clamp(-1.5, 1.5);
    }

    /// Scroll by `lines`.
    pub fn scroll(&mut self, lines: f32) {
        match self.mode {
            Mode::Fly => self.speed = (self.speed * 1.2f32.powf(lines)).clamp(0.05, 500.0),
            Mode::Orbit => self.distance = (self.distance * 0.9f32.powf(lines)).clamp(0.05, 1e4),
            Mode::Scene => {}
        }
    }

    /// Moves in fly mode: `dir` is (right, up, forward) in -1..1.
    pub fn fly(&mut self, dir: Vec3, seconds: f32) {
        if self.mode != Mode::Fly || dir == Vec3::ZERO {
            return;
        }
        let f = self.forward();
        let right = f.cross(Vec3::Y).normalize_or_zero();
        let step = (right * dir.x + Vec3::Y * dir.y + f * dir.z).normalize_or_zero();
        self.eye += (step * self.speed * seconds).as_dvec3();
    }
}

impl Default for Camera {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn taking_over_keeps_the_view() {
        let scene = View::look_at(DVec3::new(3.0, 2.0, 4.0), DVec3::ZERO, 90.0);
        for mode in [Mode::Fly, Mode::Orbit] {
            let mut c = Camera::new();
            c.take_over(mode, &scene);
            let v = c.view(scene);
            assert!((v.eye - scene.eye).length() < 1e-4, "{mode:?}: {:?}", v.eye);
            assert!((v.forward - scene.forward).length() < 1e-4, "{mode:?}");
        }
    }

    #[test]
    fn flying_forward_moves_along_the_view() {
        let scene = View::look_at(DVec3::ZERO, DVec3::new(0.0, 0.0, -1.0), 90.0);
        let mut c = Camera::new();
        c.take_over(Mode::Fly, &scene);
        c.fly(Vec3::new(0.0, 0.0, 1.0), 1.0);
        assert!((c.eye - DVec3::new(0.0, 0.0, -3.0)).length() < 1e-4);
    }
}
