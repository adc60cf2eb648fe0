//! `marcher view`: the scene in a window, with a control panel, free
//! camera, screenshots and hot reload. The window is winit's; each frame
//! the renderer's passes write their image, which `present` blits to the
//! swapchain under the egui panel.

mod builds;
mod camera;
mod error_view;
mod input;
mod panel;
mod present;
mod reload;
mod report;
mod save;

use crate::render::FromScene;
use builds::{compile_if_changed, take_builds, watch_files, Builds};
use report::{rss_kib, FrameTiming, Record, TIMING_SKIP, WARMUP_FRAMES};

use crate::render::Params;
use std::path::PathBuf;
use std::sync::mpsc::channel;
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context as _, Result};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::raw_window_handle::HasDisplayHandle;
use winit::window::{Fullscreen, Window, WindowId};

use crate::error::bad_input;
use crate::render::{CompiledScene, Renderer};
use crate::scene::Scene;
use crate::vulkan::{Device, DeviceSelector, Instance, InstanceDesc, Surface};
pub use camera::Mode as CameraMode;
use camera::{Camera, Mode};
use input::Action;
use panel::{Controls, Stats};
pub use present::PresentPath;
use present::{Drawn, Presenter};

/// A viewer run, checked before any window or device exists.
#[derive(Clone, Debug)]
pub struct ViewConfig {
    pub scene: Option<PathBuf>,
    /// A window of this size; borderless fullscreen when `None`.
    pub windowed: Option<(u32, u32)>,
    pub vsync: bool,
    pub scale: f32,
    pub frames: Option<u64>,
    pub screenshot: Option<PathBuf>,
    pub panel: bool,
    pub time: f32,
    pub paused: bool,
    /// The camera at the start.
    pub camera: Mode,
    /// (frame, width, height): ask the window for a new size at that frame.
    pub resize_at: Vec<(u64, u32, u32)>,
    pub exit_after_reloads: Option<u32>,
    /// A debug view in place of the picture (also in the panel).
    pub debug: Option<crate::scene::types::DebugView>,
    /// Print frame times and resident memory at exit.
    pub report: bool,
    pub present: PresentPath,
    pub device: Option<DeviceSelector>,
}

/// Opens the window and runs until it closes (or `--frames` is reached).
pub fn run(cfg: ViewConfig) -> Result<()> {
    let mut scene = Scene::load_or_seed(cfg.scene.as_deref())
        .map_err(|e| crate::error::BadInput(e.to_string()))?;
    for note in &scene.notes {
        eprintln!("marcher: warning: {note}");
    }
    scene.file.debug = cfg.debug;
    if let Some(p) = &cfg.screenshot {
        crate::output::check_writable(p, false)?;
    }
    let event_loop = EventLoop::new().map_err(|e| {
        anyhow::anyhow!(
            "no display to open a window on ({e}); set DISPLAY or WAYLAND_DISPLAY, or use \
             `marcher render` headless"
        )
    })?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let mut app = App {
        cfg,
        scene: Some(scene),
        running: None,
        error: None,
    };
    event_loop
        .run_app(&mut app)
        .context("running the window's event loop")?;
    match app.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

struct App {
    cfg: ViewConfig,
    scene: Option<Scene>,
    running: Option<Running>,
    error: Option<anyhow::Error>,
}

struct Running {
    // Drop order matters: everything on the device before the device, the
    // surface (inside the presenter) before the window.
    screen: Screen,
    egui_state: egui_winit::State,
    egui: egui::Context,
    device: Arc<Device>,
    window: Arc<Window>,
    builds: Builds,
    controls: Controls,
    steering: Steering,
    record: Record,
    /// The error view, while it is on.
    error_view: Option<error_view::ErrorView>,
}

/// The drawing: the renderer at its size and the presenter.
struct Screen {
    renderer: Renderer,
    presenter: Presenter,
    /// The size the renderer was made for.
    extent: [u32; 2],
    /// The render scale the renderer was made for, and whether the
    /// device's limit made its size smaller than that.
    made_scale: f32,
    limited: bool,
    resize_pending: bool,
    /// The window was destroyed from outside.
    window_gone: bool,
    screenshot_requested: bool,
}

/// The camera and what drives it: keys held, the mouse dragged.
struct Steering {
    camera: Camera,
    held: std::collections::HashSet<KeyCode>,
    dragging: bool,
    last_cursor: Option<(f64, f64)>,
    /// Control is held (Ctrl+S saves).
    ctrl: bool,
}

/// The size to render a window at: `scale` of it, but no more pixels than
/// the device can hold per-pixel buffers for (lavapipe: 8.4 million), keeping
/// the aspect; and whether that limit lowered it.
fn render_size(device: &Device, window: PhysicalSize<u32>, scale: f32) -> ((u32, u32), bool) {
    let s = scale.clamp(0.05, 1.0);
    let w = (window.width as f32 * s).round().max(1.0);
    let h = (window.height as f32 * s).round().max(1.0);
    let max = crate::render::max_pixels(device) as f32;
    if w * h <= max {
        return ((w as u32, h as u32), false);
    }
    let f = (max / (w * h)).sqrt();
    (
        (
            ((w * f).floor() as u32).max(1),
            ((h * f).floor() as u32).max(1),
        ),
        true,
    )
}

impl App {
    fn start(&mut self, event_loop: &ActiveEventLoop) -> Result<Running> {
        let scene = self.scene.take().expect("started once");
        let mut attrs =
            Window::default_attributes().with_title(format!("marcher: {}", scene.path.display()));
        attrs = match self.cfg.windowed {
            Some((w, h)) => attrs.with_inner_size(PhysicalSize::new(w, h)),
            // The monitor's size too, for a display without a window
            // manager (Xvfb), where fullscreen is only a request.
            None => {
                let monitor = event_loop
                    .primary_monitor()
                    .or_else(|| event_loop.available_monitors().next());
                let attrs = match monitor {
                    Some(m) => attrs.with_inner_size(m.size()),
                    None => attrs,
                };
                attrs.with_fullscreen(Some(Fullscreen::Borderless(None)))
            }
        };
        let window = Arc::new(
            event_loop
                .create_window(attrs)
                .context("opening a window")?,
        );

        let display = event_loop
            .display_handle()
            .context("reading the display handle")?;
        let surface_exts = ash_window::enumerate_required_extensions(display.as_raw())
            .context("asking which Vulkan extensions a window surface needs")?;
        let desc = InstanceDesc {
            // SAFETY: ash-window returns pointers to static extension names.
            extensions: surface_exts
                .iter()
                .map(|p| unsafe { std::ffi::CStr::from_ptr(*p) })
                .collect(),
            ..InstanceDesc::default()
        };
        let instance = Instance::new(&desc)?;
        let device = Device::open_on(
            instance,
            self.cfg.device.as_ref(),
            &[ash::khr::swapchain::NAME],
        )?;
        let surface = Surface::new(&device, window.as_ref())?;
        let size = window.inner_size();
        let presenter = Presenter::new(
            &device,
            surface,
            (size.width.max(1), size.height.max(1)),
            self.cfg.vsync,
            self.cfg.present,
        )?;

        let ((rw, rh), limited) = render_size(&device, size, self.cfg.scale);
        if limited {
            log::info!("rendering at {rw}x{rh}: the most pixels this device has buffers for");
        }
        let compiled = CompiledScene::new(&scene)?;
        crate::render::check_extent(&device, rw, rh).map_err(bad_input)?;
        let renderer = Renderer::new(
            &device,
            &compiled,
            [rw, rh],
            crate::render::DEFAULT_WORKGROUP,
        )?;

        let egui = egui::Context::default();
        let egui_state = egui_winit::State::new(
            egui.clone(),
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            Some(device.adapter.limits.max_image_dimension2_d as usize),
        );
        let (built_tx, built_rx) = channel();
        // The built-in seed scene is watched as scenes/seed.ron where that
        // file exists (in a checkout), so that editing it shows.
        let (watcher, file_changes) = match reload::Watcher::new(&scene) {
            Ok((w, rx)) => (Some(w), Some(rx)),
            Err(_) if !scene.path.exists() => {
                log::info!("hot reload is off: {} is not here", scene.path.display());
                (None, None)
            }
            Err(e) => {
                log::warn!("hot reload is off: {e:#}");
                (None, None)
            }
        };
        let mut controls = Controls::new(scene, self.cfg.time, self.cfg.paused, self.cfg.scale);
        controls.camera = self.cfg.camera;
        controls.builtin = self.cfg.scene.is_none();
        Ok(Running {
            screen: Screen {
                renderer,
                presenter,
                extent: [rw, rh],
                made_scale: self.cfg.scale,
                limited,
                resize_pending: false,
                window_gone: false,
                screenshot_requested: false,
            },
            egui_state,
            egui,
            device,
            window,
            builds: Builds {
                compiled,
                compiling: false,
                tx: built_tx,
                rx: built_rx,
                file_changes,
                _watcher: watcher,
                error: None,
                reloads: 0,
                frames_since_reload: 0,
            },
            controls,
            steering: Steering {
                camera: Camera::new(),
                held: Default::default(),
                dragging: false,
                last_cursor: None,
                ctrl: false,
            },
            record: Record {
                stats: Stats::new(),
                said_slow: false,
                last_instant: Instant::now(),
                frame: 0,
                rss_after_warmup: None,
                timings: Vec::new(),
                last_view: None,
            },
            error_view: None,
        })
    }

    fn fail(&mut self, event_loop: &ActiveEventLoop, e: anyhow::Error) {
        if crate::error::gave_up_the_device(&e) {
            // Nothing may be torn down under a frame the driver still runs:
            // not the window, not the event loop's display connection.
            crate::error::exit_abandoned(&e);
        }
        self.error = Some(e);
        event_loop.exit();
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.running.is_some() || self.scene.is_none() {
            return;
        }
        match self.start(event_loop) {
            Ok(r) => self.running = Some(r),
            Err(e) => self.fail(event_loop, e),
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(r) = self.running.as_mut() else {
            return;
        };
        // Destroyed from outside (not closed): nothing may ask the window
        // anything any more (winit panics on an X error then).
        if r.screen.window_gone {
            return;
        }
        if event == WindowEvent::Destroyed {
            r.screen.window_gone = true;
            event_loop.exit();
            return;
        }
        let consumed = r.egui_state.on_window_event(&r.window, &event).consumed;
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(_) | WindowEvent::ScaleFactorChanged { .. } => {
                r.screen.resize_pending = true
            }
            WindowEvent::KeyboardInput { event, .. } => {
                let PhysicalKey::Code(code) = event.physical_key else {
                    return;
                };
                let pressed = event.state == ElementState::Pressed;
                if !pressed {
                    r.steering.held.remove(&code);
                    return;
                }
                if event.repeat {
                    return;
                }
                let Some(act) = input::action(code, r.steering.ctrl) else {
                    // Movement keys are held; a text field of the panel
                    // keeps them while it has the keyboard.
                    if !r.egui.text_edit_focused() {
                        r.steering.held.insert(code);
                    }
                    return;
                };
                // The viewer's keys are its own unless a text field of the
                // panel has the keyboard (egui also claims Tab and Space
                // for its focus, which would swallow them).
                if r.egui.text_edit_focused() && !act.while_typing() {
                    return;
                }
                match act {
                    Action::TogglePanel => self.cfg.panel = !self.cfg.panel,
                    Action::ToggleFullscreen => {
                        let full = r.window.fullscreen().is_some();
                        r.window
                            .set_fullscreen((!full).then_some(Fullscreen::Borderless(None)));
                    }
                    Action::Screenshot => r.screen.screenshot_requested = true,
                    Action::Quit => event_loop.exit(),
                    Action::TogglePause => r.controls.paused = !r.controls.paused,
                    Action::ResetCamera => {
                        r.controls.camera = Mode::Scene;
                        r.steering.camera.mode = Mode::Scene;
                    }
                    Action::ErrorView => r.controls.error_view_requested = true,
                    Action::SaveScene => r.controls.save_requested = true,
                }
            }
            WindowEvent::ModifiersChanged(m) => r.steering.ctrl = m.state().control_key(),
            WindowEvent::MouseInput {
                state,
                button: MouseButton::Left,
                ..
            } => {
                r.steering.dragging = state == ElementState::Pressed && !consumed;
                r.steering.last_cursor = None;
            }
            WindowEvent::CursorMoved { position, .. } if r.steering.dragging => {
                if let Some((x, y)) = r.steering.last_cursor {
                    r.steering
                        .camera
                        .look((position.x - x) as f32, (position.y - y) as f32);
                }
                r.steering.last_cursor = Some((position.x, position.y));
            }
            WindowEvent::MouseWheel { delta, .. } if !consumed => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => (p.y / 40.0) as f32,
                };
                r.steering.camera.scroll(lines);
            }
            WindowEvent::RedrawRequested => {
                let panel = self.cfg.panel;
                match frame(r, &self.cfg, panel) {
                    Ok(true) => {}
                    Ok(false) => event_loop.exit(),
                    // Destroyed from outside before winit said so: as closed.
                    Err(e) if surface_lost(&e) => {
                        r.screen.window_gone = true;
                        event_loop.exit();
                    }
                    Err(e) => self.fail(event_loop, e),
                }
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, _event_loop: &ActiveEventLoop) {
        if let Some(r) = self.running.as_ref().filter(|r| !r.screen.window_gone) {
            r.window.request_redraw();
        }
    }

    fn exiting(&mut self, _event_loop: &ActiveEventLoop) {
        if let Some(r) = &self.running {
            // However the viewer ends (--frames, Esc, the window closed),
            // but not when it failed.
            if self.cfg.report && self.error.is_none() {
                report::print(r);
            }
            let _ = r.device.wait_idle();
        }
        // Everything on the device goes before the device, in field order.
        self.running = None;
    }
}

/// Whether an error is the window's surface going away.
fn surface_lost(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        matches!(
            c.downcast_ref::<crate::vulkan::VkError>(),
            Some(crate::vulkan::VkError::SurfaceLost)
        )
    })
}

/// One frame; `false` when the viewer is done.
fn frame(r: &mut Running, cfg: &ViewConfig, panel: bool) -> Result<bool> {
    let dt = r.record.tick();
    if !fit_to_window(r, cfg)? {
        return Ok(true); // minimised: nothing to draw into
    }
    take_builds(r)?;
    watch_files(r);
    let scene_view = advance(r, dt);
    error_view_frame(r, &scene_view)?;
    let ui = run_panel(r, panel)?;
    draw(r, cfg, &scene_view, ui)
}

/// The error view: switched on or off (X, the panel), its reference
/// rendered once built, and this frame measured against it.
fn error_view_frame(r: &mut Running, scene_view: &crate::scene::motion::View) -> Result<()> {
    if r.error_view.is_none() && !r.controls.error_view_requested {
        return Ok(());
    }
    let view = r.steering.camera.view(*scene_view);
    let shot = error_view::Shot {
        view,
        time: r.controls.time,
        extent: r.screen.extent,
        look: error_view::look(&r.controls.scene),
    };
    if std::mem::take(&mut r.controls.error_view_requested) {
        r.error_view = match r.error_view {
            Some(_) => None,
            None => {
                // The reference is of this instant.
                r.controls.paused = true;
                Some(error_view::ErrorView::start(&r.controls.scene, shot))
            }
        };
    }
    let Some(ev) = &mut r.error_view else {
        return Ok(());
    };
    ev.poll(&r.device)?;
    let params = Params::shutter(&r.controls.scene, r.controls.time, Some(&view));
    ev.measure(&r.egui, &mut r.screen.renderer, &params, shot)
}

/// Follows the window's size (and `--resize-at`); `false` while the window
/// is minimised.
fn fit_to_window(r: &mut Running, cfg: &ViewConfig) -> Result<bool> {
    for (at, w, h) in &cfg.resize_at {
        if *at == r.record.frame {
            let _ = r.window.request_inner_size(PhysicalSize::new(*w, *h));
        }
    }
    let size = r.window.inner_size();
    if size.width == 0 || size.height == 0 {
        return Ok(false);
    }
    let extent = r.screen.presenter.extent();
    if r.screen.resize_pending || size.width != extent.width || size.height != extent.height {
        r.screen.resize_pending = false;
        r.screen.presenter.resize(size.width, size.height)?;
        remake_renderer(r)?;
    }
    Ok(true)
}

/// Moves the scene's time and the camera on by `dt`; the scene's own view
/// at the new time.
fn advance(r: &mut Running, dt: f32) -> crate::scene::motion::View {
    if !r.controls.paused {
        r.controls.time += dt * r.controls.speed;
    }
    if r.controls.reset_camera {
        r.controls.reset_camera = false;
        r.controls.camera = Mode::Scene;
    }
    let scene_view = r.controls.scene.view(r.controls.time);
    if r.controls.camera != r.steering.camera.mode {
        r.steering.camera.take_over(r.controls.camera, &scene_view);
    }
    r.steering.camera.fly(input::fly_axes(&r.steering.held), dt);
    scene_view
}

/// The panel's shapes for this frame, and its texture changes (applied
/// before the draw, freed after it).
struct PanelFrame {
    primitives: Vec<egui::ClippedPrimitive>,
    pixels_per_point: f32,
    textures: Deltas,
}

/// Runs the panel; what it changed recompiles in the background or
/// remakes the renderer (a new render scale).
fn run_panel(r: &mut Running, panel: bool) -> Result<PanelFrame> {
    let input = r.egui_state.take_egui_input(&r.window);
    let mut status: Vec<String> = Vec::new();
    if r.builds.compiling {
        status.push("compiling...".into());
    }
    if r.screen.limited {
        status.push(format!(
            "rendering at {}x{}: the most pixels this device has buffers for",
            r.screen.extent[0], r.screen.extent[1]
        ));
    }
    if let Some(ev) = &r.error_view {
        status.push(ev.status(r.record.stats.gpu_ms));
    }
    let error = r.builds.error.clone();
    let mut changed = false;
    let output = {
        let controls = &mut r.controls;
        let stats = &r.record.stats;
        let error_view = &r.error_view;
        r.egui.run_ui(input, |ui| {
            if let Some(ev) = error_view {
                ev.paint(ui.ctx());
            }
            if panel {
                changed |= panel::show(ui, controls, stats, &status, error.as_deref());
            }
        })
    };
    r.egui_state
        .handle_platform_output(&r.window, output.platform_output);
    if r.controls.save_requested {
        r.controls.save_requested = false;
        save_scene(r);
    }
    if changed {
        compile_if_changed(r);
        if r.controls.scale != r.screen.made_scale {
            remake_renderer(r)?;
        }
    }
    let primitives = r.egui.tessellate(output.shapes, output.pixels_per_point);
    // Applied (set before the frame, freed after it) or, on an error,
    // cleared: egui insists that no delta is dropped unhandled.
    let mut textures = Deltas(output.textures_delta);
    r.screen.presenter.update_textures(&mut textures.0)?;
    Ok(PanelFrame {
        primitives,
        pixels_per_point: output.pixels_per_point,
        textures,
    })
}

/// The save key: the tuned scene to a new file, the camera as the view on
/// screen where it was flown or orbited; what happened is said on the
/// terminal and in the panel.
fn save_scene(r: &mut Running) {
    let view = (r.controls.camera != Mode::Scene)
        .then_some(r.record.last_view)
        .flatten();
    r.controls.saved = Some(
        match save::save_tuned(&r.controls.scene, view, r.controls.builtin) {
            Ok(path) => {
                println!("wrote {}", path.display());
                Ok(format!("saved {}", path.display()))
            }
            Err(e) => {
                eprintln!("marcher: {e:#}");
                Err(format!("{e:#}"))
            }
        },
    );
}

/// Draws the frame with the panel over it, takes a screenshot where one
/// is due, and counts the frame; `false` when the viewer is done.
fn draw(
    r: &mut Running,
    cfg: &ViewConfig,
    scene_view: &crate::scene::motion::View,
    mut ui: PanelFrame,
) -> Result<bool> {
    let view = r.steering.camera.view(*scene_view);
    r.record.last_view = Some(view);
    let params = Params::shutter(&r.controls.scene, r.controls.time, Some(&view));

    let frame = r.record.frame;
    let last = cfg.frames.is_some_and(|n| frame + 1 >= n)
        || cfg
            .exit_after_reloads
            .is_some_and(|n| r.builds.reloads >= n && r.builds.frames_since_reload >= 5);
    let want_shot = r.screen.screenshot_requested || (last && cfg.screenshot.is_some());
    let shapes =
        (!ui.primitives.is_empty()).then_some((ui.primitives.as_slice(), ui.pixels_per_point));
    let drawn = r
        .screen
        .presenter
        .draw(&mut r.screen.renderer, &params, shapes, want_shot)?;
    r.screen.presenter.free_textures(&mut ui.textures.0)?;
    match drawn {
        Drawn::Stale => {
            r.screen.resize_pending = true;
            return Ok(true);
        }
        Drawn::Shown(shown) => {
            let stats = &mut r.record.stats;
            stats.add_wall(shown.render_ms);
            stats.add_blit(shown.blit_ms);
            stats.direct = shown.direct;
            if cfg.report && frame >= TIMING_SKIP {
                r.record.timings.push(FrameTiming {
                    interval: f64::NAN,
                    render: shown.render_ms,
                    blit: shown.blit_ms,
                    direct: shown.direct,
                });
            }
            if let Some((w, h, rgba)) = shown.shot {
                let path = if last && cfg.screenshot.is_some() {
                    cfg.screenshot.clone().expect("checked")
                } else {
                    screenshot_name()
                };
                crate::output::write_png(&path, w, h, &rgba, false)?;
                println!("wrote {} ({w}x{h})", path.display());
                r.screen.screenshot_requested = false;
            }
        }
    }
    let (gpu, passes) = r.screen.renderer.times()?;
    r.record.stats.add(gpu, &passes);
    if !r.record.said_slow {
        if let Some(hint) = panel::slow_hint(r.record.stats.fps, r.controls.scale) {
            eprintln!("marcher: {hint}");
            r.record.said_slow = true;
        }
    }
    r.record.frame += 1;
    r.builds.frames_since_reload += 1;
    if r.record.frame == WARMUP_FRAMES {
        r.record.rss_after_warmup = rss_kib();
    }
    Ok(!last)
}

/// A new renderer at the window's render size, from the compiled passes.
fn remake_renderer(r: &mut Running) -> Result<()> {
    let ((rw, rh), limited) = render_size(&r.device, r.window.inner_size(), r.controls.scale);
    crate::render::check_extent(&r.device, rw, rh).map_err(anyhow::Error::msg)?;
    r.screen.extent = [rw, rh];
    r.screen.made_scale = r.controls.scale;
    r.screen.limited = limited;
    r.device.wait_idle()?;
    r.screen.renderer = Renderer::new(
        &r.device,
        &r.builds.compiled,
        r.screen.extent,
        crate::render::DEFAULT_WORKGROUP,
    )?;
    Ok(())
}

struct Deltas(egui::TexturesDelta);

impl Drop for Deltas {
    fn drop(&mut self) {
        self.0.clear();
    }
}

/// `screenshot-<seconds>.png` in the current folder, never one that exists.
fn screenshot_name() -> PathBuf {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let mut path = PathBuf::from(format!("screenshot-{secs}.png"));
    let mut n = 1;
    while path.exists() {
        path = PathBuf::from(format!("screenshot-{secs}-{n}.png"));
        n += 1;
    }
    path
}
