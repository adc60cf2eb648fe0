//! The control panel: the seed's controls, every effect the scene can have,
//! the accuracy knobs, time, camera, and the frame rate with each pass's
//! GPU time.

use std::time::{Duration, Instant};

use egui::{Color32, RichText};

use super::camera::Mode;
use crate::scene::types::{
    Anim, DebugView, Effect, EffectKind, Light, NormalEstimator, ShadowMethod, Shadows,
};
use crate::scene::Scene;

/// What the panel edits.
pub struct Controls {
    pub scene: Scene,
    /// Effects switched off, kept so switching them back restores them.
    pub stash: Vec<Effect>,
    pub time: f32,
    pub paused: bool,
    pub speed: f32,
    pub scale: f32,
    pub camera: Mode,
    pub reset_camera: bool,
    /// The error view's button (or X) was pressed: switch it.
    pub error_view_requested: bool,
    /// The save button (or Ctrl+S) was pressed: write the tuned scene.
    pub save_requested: bool,
    /// What the last save did: the file written, or why not.
    pub saved: Option<Result<String, String>>,
    /// The scene is the built-in one (no file named): saved in the
    /// current folder.
    pub builtin: bool,
}

impl Controls {
    pub fn new(scene: Scene, time: f32, paused: bool, scale: f32) -> Self {
        let mut c = Self {
            scene,
            stash: Vec::new(),
            time,
            paused,
            speed: 1.0,
            scale,
            camera: Mode::Scene,
            reset_camera: false,
            error_view_requested: false,
            save_requested: false,
            saved: None,
            builtin: false,
        };
        c.restock();
        c
    }

    /// Offers every effect the scene lacks, with the seed's settings.
    pub fn restock(&mut self) {
        let defaults = [
            Effect::Shadows(Shadows::Soft { k: 32.0 }),
            Effect::Glow {
                color: [1.0, 0.6, 0.8],
                intensity: 1.0,
                radius: 0.3,
            },
            Effect::Attenuation { coefficient: 0.05 },
            Effect::Fog {
                color: None,
                density: 0.05,
            },
            Effect::Reflections { bounces: 2 },
            Effect::AmbientOcclusion {
                samples: 5,
                distance: 0.5,
                strength: 1.0,
            },
            Effect::AntiAliasing { samples: 4 },
            Effect::MotionBlur {
                shutter: 1.0 / 60.0,
                samples: 4,
            },
        ];
        self.stash.clear();
        for d in defaults {
            if !self.scene.has_effect(d.kind()) {
                self.stash.push(d);
            }
        }
    }

    fn toggle(&mut self, kind: EffectKind, on: bool) {
        if on {
            if let Some(i) = self.stash.iter().position(|e| e.kind() == kind) {
                let e = self.stash.remove(i);
                self.scene.file.effects.push(e);
                if kind == EffectKind::Reflections {
                    // Or there is nothing to see.
                    self.scene.make_reflective();
                }
            }
        } else if let Some(i) = self
            .scene
            .file
            .effects
            .iter()
            .position(|e| e.kind() == kind)
        {
            let e = self.scene.file.effects.remove(i);
            self.stash.push(e);
        }
    }
}

/// Frame rate and GPU times, averaged over the last second.
pub struct Stats {
    since: Instant,
    frames: u32,
    sums: Vec<(&'static str, f64)>,
    total: f64,
    wall: f64,
    blit: f64,
    pub fps: f64,
    /// Wall-clock milliseconds of the renderer's submission.
    pub wall_ms: f64,
    /// GPU milliseconds of the blit to the window.
    pub blit_ms: f64,
    pub passes: Vec<(&'static str, f64)>,
    pub gpu_ms: f64,
    /// The last frame was written straight into the swapchain image.
    pub direct: bool,
}

impl Stats {
    pub fn new() -> Self {
        Self {
            since: Instant::now(),
            frames: 0,
            sums: Vec::new(),
            total: 0.0,
            wall: 0.0,
            blit: 0.0,
            fps: 0.0,
            wall_ms: 0.0,
            blit_ms: 0.0,
            passes: Vec::new(),
            gpu_ms: 0.0,
            direct: false,
        }
    }

    pub fn add_wall(&mut self, ms: f64) {
        self.wall += ms;
    }

    pub fn add_blit(&mut self, ms: Option<f64>) {
        self.blit += ms.unwrap_or(0.0);
    }

    pub fn add(&mut self, gpu_ms: Option<f64>, passes: &[crate::render::PassTime]) {
        self.frames += 1;
        self.total += gpu_ms.unwrap_or(0.0);
        if self
            .sums
            .iter()
            .map(|s| s.0)
            .ne(passes.iter().map(|p| p.name))
        {
            self.sums = passes.iter().map(|p| (p.name, 0.0)).collect();
        }
        for (s, p) in self.sums.iter_mut().zip(passes) {
            s.1 += p.ms;
        }
        let elapsed = self.since.elapsed();
        if elapsed >= Duration::from_secs(1) {
            let n = f64::from(self.frames);
            self.fps = n / elapsed.as_secs_f64();
            self.gpu_ms = self.total / n;
            self.wall_ms = self.wall / n;
            self.wall = 0.0;
            self.blit_ms = self.blit / n;
            self.blit = 0.0;
            self.passes = self.sums.iter().map(|(k, v)| (*k, v / n)).collect();
            self.frames = 0;
            self.total = 0.0;
            for s in &mut self.sums {
                s.1 = 0.0;
            }
            self.since = Instant::now();
        }
    }
}

impl Default for Stats {
    fn default() -> Self {
        Self::new()
    }
}

/// Below this many frames a second the panel says how to get more.
const SLOW_FPS: f64 = 10.0;

/// What the panel says when frames are slow: the rate, and the render
/// scale that would bring it to about `SLOW_FPS` (a frame's cost goes with
/// its pixels, the square of the scale); `None` when frames are not slow
/// or not yet measured.
pub fn slow_hint(fps: f64, scale: f32) -> Option<String> {
    if !(fps > 0.0 && fps < SLOW_FPS) {
        return None;
    }
    let wanted = (f64::from(scale) * (fps / SLOW_FPS).sqrt()).clamp(0.1, 1.0);
    if f64::from(scale) <= 0.1 + 1e-6 {
        return Some(format!(
            "slow: {fps:.1} fps at the smallest render scale; a smaller window, fewer effects \
             or the fast march method would help"
        ));
    }
    Some(format!(
        "slow: {fps:.1} fps. A render scale of {wanted:.2} (the render scale slider, or \
         marcher view --scale {wanted:.2}) would give about {SLOW_FPS:.0}"
    ))
}

/// Draws the panel; returns whether anything was changed.
pub fn show(
    ui: &mut egui::Ui,
    c: &mut Controls,
    stats: &Stats,
    status: &[String],
    error: Option<&str>,
) -> bool {
    let mut changed = false;
    egui::Panel::left("controls")
        .resizable(false)
        .default_size(260.0)
        .show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                ui.heading("marcher");
                ui.label(c.scene.path.display().to_string());
                // Averaged over each second: a dash until one has passed.
                let measured = stats.fps > 0.0;
                let n = |v: f64, places: usize| {
                    if measured {
                        format!("{v:.places$}")
                    } else {
                        "-".to_string()
                    }
                };
                ui.label(format!("{} fps; render {} ms wall", n(stats.fps, 1), n(stats.wall_ms, 1)));
                ui.label(format!("GPU timestamps {} ms:", n(stats.gpu_ms, 2)));
                for (name, ms) in &stats.passes {
                    ui.label(format!("  {name}: {ms:.2} ms"));
                }
                if stats.direct {
                    ui.label("  (written to the window directly: no blit)");
                } else {
                    ui.label(format!("  blit: {} ms", n(stats.blit_ms, 2)));
                }
                for s in status {
                    ui.label(RichText::new(s).color(Color32::LIGHT_BLUE));
                }
                if let Some(e) = error {
                    ui.label(RichText::new(e).color(Color32::from_rgb(255, 110, 110)));
                }
                ui.separator();
                changed |= time_and_camera(ui, c);
                ui.separator();
                changed |= lighting(ui, c);
                ui.separator();
                changed |= lights(ui, c);
                ui.separator();
                changed |= materials(ui, c);
                ui.separator();
                changed |= effects(ui, c);
                ui.separator();
                changed |= accuracy(ui, c);
                ui.separator();
                ui.label("Tab or F1 hides this panel; F11 fullscreen; F12 screenshot; Ctrl+S saves the scene as tuned; Space pauses; R resets the camera; X the error view; Esc quits");
                // Last, so that its coming and going moves no control.
                if let Some(hint) = slow_hint(stats.fps, c.scale) {
                    ui.separator();
                    ui.label(RichText::new(hint).color(Color32::from_rgb(255, 190, 90)));
                }
            });
        });
    changed
}

fn time_and_camera(ui: &mut egui::Ui, c: &mut Controls) -> bool {
    let mut changed = false;
    ui.horizontal(|ui| {
        changed |= ui.checkbox(&mut c.paused, "paused").changed();
        changed |= ui
            .add(slider(&mut c.speed, 0.0..=4.0).text("speed"))
            .changed();
    });
    changed |= ui
        .add(slider(&mut c.time, 0.0..=120.0).text("time s"))
        .changed();
    ui.horizontal(|ui| {
        ui.label("camera");
        changed |= ui
            .radio_value(&mut c.camera, Mode::Scene, "scene")
            .changed();
        changed |= ui.radio_value(&mut c.camera, Mode::Fly, "fly").changed();
        changed |= ui
            .radio_value(&mut c.camera, Mode::Orbit, "orbit")
            .changed();
    });
    ui.horizontal(|ui| {
        if ui.button("reset camera (R)").clicked() {
            c.reset_camera = true;
            changed = true;
        }
        if ui
            .button("save as new file (Ctrl+S)")
            .on_hover_text(
                "the scene with what you tuned here, beside it as <name>-tuned.ron (never over \
                 a file); a flown or orbited camera as a LookAt",
            )
            .clicked()
        {
            c.save_requested = true;
        }
    });
    match &c.saved {
        Some(Ok(s)) => {
            ui.label(RichText::new(s).color(Color32::LIGHT_GREEN));
        }
        Some(Err(e)) => {
            ui.label(RichText::new(e).color(Color32::from_rgb(255, 110, 110)));
        }
        None => {}
    }
    changed |= ui
        .add(slider(&mut c.scale, 0.1..=1.0).text("render scale"))
        .changed();
    changed
}

fn lighting(ui: &mut egui::Ui, c: &mut Controls) -> bool {
    let l = &mut c.scene.file.lighting;
    let mut changed = false;
    ui.label("lighting");
    changed |= ui
        .add(slider(&mut l.ambient, 0.0..=1.0).text("ambient"))
        .changed();
    changed |= ui
        .add(slider(&mut l.diffuse, 0.0..=2.0).text("diffuse"))
        .changed();
    changed |= ui
        .add(slider(&mut l.specular, 0.0..=2.0).text("specular"))
        .changed();
    changed |= ui
        .add(
            slider(&mut l.shininess, 1.0..=256.0)
                .logarithmic(true)
                .text("shininess"),
        )
        .changed();
    changed
}

/// A slider that never changes a value it is only showing: one outside
/// its range (a light of intensity 20, a shininess of 500) stays as the
/// scene has it until dragged, so that drawing the panel, and saving the
/// scene, changes nothing not touched.
fn slider<Num: egui::emath::Numeric>(
    value: &mut Num,
    range: std::ops::RangeInclusive<Num>,
) -> egui::Slider<'_> {
    egui::Slider::new(value, range).clamping(egui::SliderClamping::Edits)
}

/// A colour swatch that opens a picker. The renderer writes its colours
/// to the image as they are (8-bit UNORM, no transfer curve), so a scene's
/// colour is what a display shows for it: the picker's sRGB. Only a pick
/// changes the value (to 1/255 steps); a colour above 1 shows clamped.
fn color_button(ui: &mut egui::Ui, color: &mut [f32; 3]) -> bool {
    let mut srgb = color.map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8);
    let changed = ui.color_edit_button_srgb(&mut srgb).changed();
    if changed {
        *color = srgb.map(|c| f32::from(c) / 255.0);
    }
    changed
}

/// Each light's colour and intensity.
fn lights(ui: &mut egui::Ui, c: &mut Controls) -> bool {
    let mut changed = false;
    ui.label("lights");
    for (i, light) in c.scene.file.lights.iter_mut().enumerate() {
        let (kind, color, intensity) = match light {
            Light::Point {
                color, intensity, ..
            } => ("point", color, intensity),
            Light::Directional {
                color, intensity, ..
            } => ("directional", color, intensity),
        };
        ui.horizontal(|ui| {
            changed |= color_button(ui, color);
            changed |= ui
                .add(
                    slider(intensity, 0.0..=8.0)
                        .logarithmic(true)
                        .smallest_positive(0.01)
                        .text(format!("{kind} light {}", i + 1)),
                )
                .changed();
        });
    }
    changed
}

/// Each material's colour (where it does not move), how much light it
/// gives off, and how much it reflects (seen with Reflections on).
fn materials(ui: &mut egui::Ui, c: &mut Controls) -> bool {
    let mut changed = false;
    ui.label("materials");
    for (name, m) in &mut c.scene.file.materials {
        ui.horizontal(|ui| {
            match &mut m.color {
                Anim::Fixed(color) => changed |= color_button(ui, color),
                Anim::Moving(_) => {
                    ui.label("(moves)");
                }
            }
            ui.label(name.as_str());
        });
        changed |= ui
            .add(slider(&mut m.reflectivity, 0.0..=1.0).text("reflects"))
            .changed();
        if let Anim::Fixed(e) = &mut m.emission {
            changed |= ui.add(slider(e, 0.0..=4.0).text("emission")).changed();
        }
    }
    changed
}

fn effects(ui: &mut egui::Ui, c: &mut Controls) -> bool {
    let mut changed = false;
    ui.label("effects (switching one recompiles in the background)");
    for kind in [
        EffectKind::Shadows,
        EffectKind::Glow,
        EffectKind::Attenuation,
        EffectKind::Fog,
        EffectKind::Reflections,
        EffectKind::AmbientOcclusion,
        EffectKind::AntiAliasing,
        EffectKind::MotionBlur,
    ] {
        let mut on = c.scene.has_effect(kind);
        if ui.checkbox(&mut on, kind.name()).changed() {
            c.toggle(kind, on);
            changed = true;
        }
    }
    let file = &mut c.scene.file;
    for e in &mut file.effects {
        changed |= match e {
            Effect::Shadows(s) => {
                let mut method = s.method();
                let mut k = s.k().unwrap_or(32.0);
                let mut ch = false;
                ui.horizontal(|ui| {
                    ui.label("shadows");
                    for m in ShadowMethod::ALL {
                        let label = format!("{m:?}").to_lowercase();
                        ch |= ui.radio_value(&mut method, m, label).changed();
                    }
                });
                if method != ShadowMethod::Hard {
                    ch |= ui
                        .add(
                            slider(&mut k, 1.0..=128.0)
                                .logarithmic(true)
                                .text("penumbra k"),
                        )
                        .changed();
                }
                *s = method.with_k(k);
                ch
            }
            Effect::Glow {
                intensity, radius, ..
            } => {
                ui.add(slider(intensity, 0.0..=4.0).text("glow intensity"))
                    .changed()
                    | ui.add(slider(radius, 0.01..=2.0).text("glow radius"))
                        .changed()
            }
            Effect::Attenuation { coefficient } => ui
                .add(slider(coefficient, 0.0..=0.5).text("attenuation"))
                .changed(),
            Effect::Fog { density, .. } => ui
                .add(
                    slider(density, 0.001..=1.0)
                        .logarithmic(true)
                        .text("fog density"),
                )
                .changed(),
            Effect::Reflections { bounces } => ui
                .add(slider(bounces, 1..=8).text("reflection bounces"))
                .changed(),
            Effect::AmbientOcclusion {
                samples,
                distance,
                strength,
            } => {
                ui.add(slider(samples, 1..=32).text("AO samples")).changed()
                    | ui.add(slider(distance, 0.01..=2.0).text("AO distance"))
                        .changed()
                    | ui.add(slider(strength, 0.0..=4.0).text("AO strength"))
                        .changed()
            }
            Effect::AntiAliasing { samples } => ui
                .add(slider(samples, 1..=16).text("samples per pixel"))
                .changed(),
            Effect::DepthOfField {
                aperture, focus, ..
            } => {
                ui.add(slider(aperture, 0.0..=0.5).text("aperture"))
                    .changed()
                    | ui.add(
                        slider(focus, 0.1..=50.0)
                            .logarithmic(true)
                            .text("focus distance"),
                    )
                    .changed()
            }
            Effect::Sky { sun, glow, .. } => {
                ui.add(slider(sun, 0.0..=5.0).text("sun (degrees)"))
                    .changed()
                    | ui.add(slider(glow, 0.0..=2.0).text("sun glow")).changed()
            }
            Effect::MotionBlur { shutter, samples } => {
                ui.add(
                    slider(shutter, 0.001..=0.5)
                        .logarithmic(true)
                        .text("shutter (s)"),
                )
                .changed()
                    | ui.add(slider(samples, 1..=16).text("blur samples"))
                        .changed()
            }
        };
    }
    changed
}

fn accuracy(ui: &mut egui::Ui, c: &mut Controls) -> bool {
    let mut changed = false;
    ui.horizontal(|ui| {
        ui.label("accuracy");
        if ui
            .button("error view (X)")
            .on_hover_text("FLIP of each frame against a converged reference of this view")
            .clicked()
        {
            c.error_view_requested = true;
        }
    });
    let m = &mut c.scene.file.march;
    changed |= ui
        .add(
            slider(&mut m.hit_epsilon, 1e-5..=0.1)
                .logarithmic(true)
                .text("hit epsilon"),
        )
        .changed();
    changed |= ui
        .add(
            slider(&mut m.max_steps, 8..=2000)
                .logarithmic(true)
                .text("step cap"),
        )
        .changed();
    changed |= ui
        .add(
            slider(&mut m.max_distance, 1.0..=500.0)
                .logarithmic(true)
                .text("ray length"),
        )
        .changed();
    changed |= ui
        .add(
            slider(&mut m.shadow_steps, 4..=1024)
                .logarithmic(true)
                .text("shadow steps"),
        )
        .changed();
    ui.horizontal(|ui| {
        ui.label("normals");
        changed |= ui
            .radio_value(&mut m.normal, NormalEstimator::Forward, "forward")
            .changed();
        changed |= ui
            .radio_value(&mut m.normal, NormalEstimator::Central, "central")
            .changed();
        changed |= ui
            .radio_value(&mut m.normal, NormalEstimator::Tetrahedral, "tetrahedral")
            .changed();
    });
    changed |= ui
        .checkbox(&mut m.robust, "robust")
        .on_hover_text(
            "float-spacing floors, rays out of steps next to a surface shaded as hits, \
             repetition across cell walls, shadows that reach the light; off: the naive march",
        )
        .changed();
    let debug = &mut c.scene.file.debug;
    ui.horizontal_wrapped(|ui| {
        ui.label("debug view");
        changed |= ui.radio_value(debug, None, "off").changed();
        for v in [
            DebugView::Steps,
            DebugView::Exhausted,
            DebugView::Normals,
            DebugView::Nan,
        ] {
            let name = format!("{v:?}").to_lowercase();
            changed |= ui.radio_value(debug, Some(v), name).changed();
        }
    });
    changed
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Drawing the panel changes no value it shows, however far outside
    /// its sliders' ranges (or the save key would write what was never
    /// touched).
    #[test]
    fn drawing_the_panel_changes_nothing() {
        let scene = Scene::from_source(
            "Scene(lights: [Point(position: (0, 5, 3), intensity: 20)], \
             materials: { \"m\": (emission: 6, reflectivity: 0) }, \
             effects: [Fog(density: 3), Glow(intensity: 9, radius: 5), Reflections(bounces: 2)], \
             lighting: (shininess: 500, ambient: 1.5), \
             march: (max_steps: 5000, max_distance: 900, hit_epsilon: 0.5, shadow_steps: 2000), \
             root: Material(name: \"m\", of: Sphere(radius: 1)))",
            std::path::Path::new("wide.ron"),
        )
        .unwrap();
        let before = scene.file.clone();
        let mut c = Controls::new(scene, 1.0, true, 1.0);
        let ctx = egui::Context::default();
        for _ in 0..2 {
            let mut out = ctx.run_ui(egui::RawInput::default(), |ui| {
                show(ui, &mut c, &Stats::new(), &[], None);
            });
            out.textures_delta.clear();
        }
        assert_eq!(c.scene.file, before);
    }

    #[test]
    fn slow_frames_name_the_scale_that_would_do() {
        assert_eq!(slow_hint(30.0, 1.0), None);
        assert_eq!(slow_hint(0.0, 1.0), None);
        let h = slow_hint(2.5, 1.0).unwrap();
        // A quarter of the frame rate wanted: half the scale.
        assert!(h.contains("2.5 fps") && h.contains("--scale 0.50"), "{h}");
        assert!(slow_hint(1.0, 0.1).unwrap().contains("smallest"));
    }
}
