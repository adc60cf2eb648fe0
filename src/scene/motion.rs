//! Cameras and lights as functions of time.

use glam::Vec3;

/// A camera's frame at one instant: eye, unit basis, and field of view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    pub eye: Vec3,
    pub forward: Vec3,
    pub right: Vec3,
    pub up: Vec3,
    /// tan of half the horizontal field of view.
    pub tan_half_fov: f32,
}

impl View {
    /// Looks from `eye` at `target` with world up +Y. The eye must not be
    /// straight above or below the target (the basis would be undefined).
    pub fn look_at(eye: Vec3, target: Vec3, hfov_degrees: f32) -> Self {
        let forward = (target - eye).normalize();
        let right = forward.cross(Vec3::Y).normalize();
        let up = right.cross(forward);
        Self {
            eye,
            forward,
            right,
            up,
            tan_half_fov: (hfov_degrees.to_radians() * 0.5).tan(),
        }
    }

    /// The pixel (x right, y down, centres at +0.5) a world point lands on
    /// in a `width` x `height` image, as the shader casts rays; `None`
    /// behind the eye.
    pub fn project(&self, point: Vec3, width: u32, height: u32) -> Option<(f32, f32)> {
        let d = point - self.eye;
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

/// The seed's camera: circles the Y axis at a fixed distance and height,
/// always looking at the target.
#[derive(Clone, Debug, PartialEq)]
pub struct OrbitCamera {
    pub target: Vec3,
    pub distance: f32,
    /// Angle below the horizontal, radians.
    pub pitch: f32,
    /// Turn rate about Y, radians per second.
    pub speed: f32,
    /// Angle about Y at t = 0, radians (0 puts the eye on +Z).
    pub phase: f32,
    /// Horizontal field of view, degrees.
    pub hfov: f32,
}

impl OrbitCamera {
    pub fn seed() -> Self {
        Self {
            target: Vec3::ZERO,
            distance: 9.0,
            pitch: 0.5,
            speed: 0.5,
            phase: 0.0,
            hfov: 90.0,
        }
    }

    pub fn at(&self, t: f32) -> View {
        let yaw = self.phase + self.speed * t;
        let (sy, cy) = yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        let eye = self.target + self.distance * Vec3::new(cp * sy, sp, cp * cy);
        View::look_at(eye, self.target, self.hfov)
    }
}

/// The seed's light: swings along X above the scene,
/// at `centre + amplitude * sin(rate * t)`.
#[derive(Clone, Debug, PartialEq)]
pub struct SwingLight {
    pub centre: Vec3,
    pub amplitude: Vec3,
    /// Radians per second.
    pub rate: f32,
}

impl SwingLight {
    pub fn seed() -> Self {
        Self {
            centre: Vec3::new(0.0, 10.0, 0.0),
            amplitude: Vec3::new(5.0, 0.0, 0.0),
            rate: 5.0,
        }
    }

    pub fn at(&self, t: f32) -> Vec3 {
        self.centre + self.amplitude * (self.rate * t).sin()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orbit_keeps_its_distance_and_pitch() {
        let cam = OrbitCamera::seed();
        for t in [0.0, 1.0, 7.3] {
            let v = cam.at(t);
            assert!((v.eye.length() - 9.0).abs() < 1e-4);
            // Looking at the origin from above: forward points down by the pitch.
            assert!((v.forward.y + 0.5f32.sin()).abs() < 1e-5);
            assert!(v.right.dot(v.forward).abs() < 1e-5 && v.up.dot(v.forward).abs() < 1e-5);
            assert!(v.up.y > 0.0);
        }
        // 90 degrees horizontally: tan(45) = 1.
        assert!((cam.at(0.0).tan_half_fov - 1.0).abs() < 1e-6);
    }

    #[test]
    fn the_target_projects_to_the_image_centre() {
        let v = OrbitCamera::seed().at(1.0);
        let (x, y) = v.project(Vec3::ZERO, 640, 360).unwrap();
        assert!((x - 320.0).abs() < 1e-3 && (y - 180.0).abs() < 1e-3);
        // 90 degrees across: a point at 45 degrees right of the axis is on the edge.
        let edge = v.eye + v.forward + v.right;
        let (x, _) = v.project(edge, 640, 360).unwrap();
        assert!((x - 640.0).abs() < 1e-2);
        assert!(v.project(v.eye - v.forward, 640, 360).is_none());
    }

    #[test]
    fn seed_light_swings_along_x() {
        let l = SwingLight::seed();
        assert_eq!(l.at(0.0), Vec3::new(0.0, 10.0, 0.0));
        let p = l.at(1.0);
        assert!((p.x - 5.0 * 5.0f32.sin()).abs() < 1e-5 && p.y == 10.0 && p.z == 0.0);
    }
}
