//! The viewer's error view (X, or the panel's button): a converged
//! reference of the current view (every accuracy knob at its most
//! accurate, `sweep::reference`) is compiled in the background and rendered
//! once, on the viewer's thread (that one frame takes the reference's
//! time); from then on the window shows FLIP's heatmap of each frame
//! against it, and the panel the mean FLIP beside the frame's
//! milliseconds, while the accuracy sliders move. Time pauses while it is
//! on; a moved camera, a new window size or a change to the scene other
//! than its accuracy knobs (a reload, a light, an effect switched) makes
//! the reference stale (X twice makes a new one).

use std::sync::mpsc::{channel, Receiver};

use anyhow::Result;

use crate::profile::metrics::{flip_map, heatmap};
use crate::render::{CompiledScene, FromScene, Params, Renderer};
use crate::scene::motion::View;
use crate::scene::Scene;

/// What the reference is of: the camera, the time, the image size and the
/// scene's look (`look`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Shot {
    pub view: View,
    pub time: f32,
    pub extent: [u32; 2],
    pub look: u64,
}

/// A fingerprint of everything in `scene` the reference depends on beyond
/// the accuracy knobs, which the reference sets itself and the user moves
/// to see the error change: the shapes, camera, lights, materials,
/// lighting, background, debug view, `Glsl` sources and effects
/// (anti-aliasing, occlusion samples and bounces by kind only).
pub(super) fn look(scene: &Scene) -> u64 {
    use crate::scene::types::Effect;
    use std::hash::{Hash as _, Hasher as _};
    let f = &scene.file;
    let effects: Vec<String> = f
        .effects
        .iter()
        .map(|e| match e {
            // The counts the reference sets itself; the rest is the look.
            Effect::AntiAliasing { .. } | Effect::Reflections { .. } => format!("{:?}", e.kind()),
            Effect::AmbientOcclusion {
                distance, strength, ..
            } => format!("AmbientOcclusion {distance:?} {strength:?}"),
            other => format!("{other:?}"),
        })
        .collect();
    let sources: Vec<&str> = scene.user_files.iter().map(|u| u.source.as_str()).collect();
    let text = format!(
        "{:?}{:?}{:?}{:?}{:?}{:?}{:?}{:?}{effects:?}{sources:?}",
        f.camera, f.lights, f.materials, f.lighting, f.background, f.defs, f.root, f.debug
    );
    let mut h = std::collections::hash_map::DefaultHasher::new();
    text.hash(&mut h);
    h.finish()
}

pub(super) enum ErrorView {
    /// The reference's shaders compiling on another thread.
    Compiling {
        rx: Receiver<std::result::Result<(Scene, CompiledScene), String>>,
        shot: Shot,
    },
    /// The reference's pixels; the last frame's mean FLIP and heatmap.
    Ready {
        reference: Box<crate::render::Frame>,
        shot: Shot,
        flip: Option<f64>,
        texture: Option<egui::TextureHandle>,
    },
    Failed(String),
}

impl ErrorView {
    /// Starts the reference of `scene` as seen in `shot`.
    pub(super) fn start(scene: &Scene, shot: Shot) -> Self {
        let (tx, rx) = channel();
        let reference = crate::profile::sweep::reference(scene);
        std::thread::spawn(move || {
            let built = CompiledScene::new(&reference)
                .map(|c| (reference, c))
                .map_err(|e| format!("{e:#}"));
            let _ = tx.send(built);
        });
        ErrorView::Compiling { rx, shot }
    }

    /// Renders the reference once its shaders are built.
    pub(super) fn poll(&mut self, device: &std::sync::Arc<crate::vulkan::Device>) -> Result<()> {
        let ErrorView::Compiling { rx, shot } = self else {
            return Ok(());
        };
        let Ok(built) = rx.try_recv() else {
            return Ok(());
        };
        let shot = *shot;
        // A reference that cannot be made is said on the panel and the
        // viewer goes on; a device given up on (lost, or a frame past the
        // timeout) ends the viewer as anywhere else.
        let (scene, compiled) = match built {
            Ok(b) => b,
            Err(e) => {
                *self = ErrorView::Failed(e);
                return Ok(());
            }
        };
        let rendered = Renderer::new(
            device,
            &compiled,
            shot.extent,
            crate::render::DEFAULT_WORKGROUP,
        )
        .and_then(|mut r| r.frame_at(&Params::shutter(&scene, shot.time, Some(&shot.view))));
        let rendered = match rendered {
            Err(e) if crate::error::gave_up_the_device(&e) => return Err(e),
            other => other.map_err(|e| format!("{e:#}")),
        };
        *self = match rendered {
            Ok(reference) => {
                println!("error view: the reference is ready");
                ErrorView::Ready {
                    reference: Box::new(reference),
                    shot,
                    flip: None,
                    texture: None,
                }
            }
            Err(e) => ErrorView::Failed(e),
        };
        Ok(())
    }

    /// FLIP of this frame against the reference, as the window's texture,
    /// where the view is still the reference's.
    pub(super) fn measure(
        &mut self,
        ctx: &egui::Context,
        renderer: &mut Renderer,
        params: &[Params],
        now: Shot,
    ) -> Result<()> {
        let ErrorView::Ready {
            reference,
            shot,
            flip,
            texture,
        } = self
        else {
            return Ok(());
        };
        if *shot != now {
            *flip = None;
            return Ok(());
        }
        let frame = renderer.frame_at(params)?;
        let (map, mean) = flip_map(&frame, reference);
        let [w, h] = shot.extent;
        let rgba = heatmap(&map, w, h);
        let image = egui::ColorImage::from_rgba_unmultiplied([w as usize, h as usize], &rgba);
        match texture {
            Some(t) => t.set(image, egui::TextureOptions::NEAREST),
            None => {
                *texture =
                    Some(ctx.load_texture("error view", image, egui::TextureOptions::NEAREST))
            }
        }
        *flip = Some(mean);
        Ok(())
    }

    /// The panel's line.
    pub(super) fn status(&self, gpu_ms: f64) -> String {
        match self {
            ErrorView::Compiling { .. } => {
                "error view: rendering a converged reference...".to_string()
            }
            ErrorView::Ready { flip: Some(f), .. } => format!(
                "error view: FLIP {f:.4} against the reference, at {gpu_ms:.2} ms a frame (X leaves)"
            ),
            ErrorView::Ready { flip: None, .. } => {
                "error view: the view or the scene changed since the reference; X twice makes a new one".into()
            }
            ErrorView::Failed(e) => format!("error view: the reference failed: {e}"),
        }
    }

    /// Paints the heatmap over the whole window, under the panel.
    pub(super) fn paint(&self, ctx: &egui::Context) {
        if let ErrorView::Ready {
            texture: Some(t),
            flip: Some(_),
            ..
        } = self
        {
            let rect = ctx.content_rect();
            ctx.layer_painter(egui::LayerId::background()).image(
                t.id(),
                rect,
                egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
                egui::Color32::WHITE,
            );
        }
    }

    /// The last mean FLIP, for `--report`.
    pub(super) fn last(&self) -> Option<f64> {
        match self {
            ErrorView::Ready { flip, .. } => *flip,
            _ => None,
        }
    }
}
