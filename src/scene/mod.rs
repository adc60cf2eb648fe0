//! What is rendered: the camera and light motion and the shading knobs.
//! Today this is the seed scene (seed report, section 3.4) with its
//! defaults; scene files will fill the same types.

mod motion;

pub use motion::{OrbitCamera, SwingLight};

use crate::render::Params;

/// Shading and accuracy knobs. Each maps to one uniform, so changing one
/// needs no recompile.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    pub ambient: f32,
    pub diffuse: f32,
    pub specular: f32,
    pub shininess: f32,
    pub glow: bool,
    pub glow_color: [f32; 3],
    pub glow_intensity: f32,
    /// Distance from a glowing surface within which the glow gathers.
    pub glow_radius: f32,
    pub attenuation: bool,
    /// Exponential fall-off per unit of distance.
    pub attenuation_coefficient: f32,
    pub shadows: bool,
    /// Penumbra factor k of the soft shadow (larger is harder).
    pub shadow_k: f32,
    pub shadow_steps: u32,
    pub max_steps: u32,
    pub max_distance: f32,
    pub hit_epsilon: f32,
}

impl Default for Settings {
    /// The seed's defaults.
    fn default() -> Self {
        Self {
            ambient: 0.2,
            diffuse: 0.8,
            specular: 0.5,
            shininess: 16.0,
            glow: true,
            glow_color: [1.0, 0.6, 0.8],
            glow_intensity: 1.0,
            glow_radius: 0.3,
            attenuation: true,
            attenuation_coefficient: 0.05,
            shadows: true,
            shadow_k: 32.0,
            shadow_steps: 64,
            max_steps: 100,
            max_distance: 40.0,
            hit_epsilon: 0.001,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub camera: OrbitCamera,
    pub light: SwingLight,
    pub light_color: [f32; 3],
    pub settings: Settings,
}

impl Scene {
    /// The seed scene: three Menger sponges over a plane, an orbiting camera
    /// and a swinging light.
    pub fn seed() -> Self {
        Self {
            camera: OrbitCamera::seed(),
            light: SwingLight::seed(),
            light_color: [1.0, 1.0, 1.0],
            settings: Settings::default(),
        }
    }

    /// The uniform block for time `t` (seconds) at the given image size.
    pub fn params(&self, t: f32, width: u32, height: u32) -> Params {
        let s = &self.settings;
        let view = self.camera.at(t);
        let light = self.light.at(t);
        let [r, g, b] = s.glow_color;
        Params {
            cam_pos: view.eye.extend(view.tan_half_fov).to_array(),
            cam_right: view.right.extend(0.0).to_array(),
            cam_up: view.up.extend(0.0).to_array(),
            cam_fwd: view.forward.extend(0.0).to_array(),
            light_pos: light.extend(1.0).to_array(),
            light_color: [
                self.light_color[0],
                self.light_color[1],
                self.light_color[2],
                1.0,
            ],
            glow: [r, g, b, s.glow_intensity],
            phong: [s.ambient, s.diffuse, s.specular, s.shininess],
            march: [
                s.hit_epsilon,
                s.max_distance,
                s.glow_radius,
                s.attenuation_coefficient,
            ],
            shadow: [s.shadow_k, 0.0, 0.0, 0.0],
            counts: [s.max_steps, s.shadow_steps, width, height],
            flags: [
                u32::from(s.shadows),
                u32::from(s.attenuation),
                u32::from(s.glow),
                0,
            ],
        }
    }
}
