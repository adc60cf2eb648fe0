//! The viewer's background builds: the panel's recompiles and the file
//! watcher's reloads run on other threads while the old pipelines keep
//! drawing, and are swapped in when they finish.

use std::sync::mpsc::{Receiver, Sender};

use anyhow::Result;

use super::{reload, remake_renderer, Running};
use crate::render::{CodeKey, CompiledScene};
use crate::scene::Scene;

/// What a background compile (or reload) hands back.
pub(super) enum Built {
    Code(std::result::Result<CompiledScene, String>),
    Reloaded(Box<Scene>, CompiledScene),
    ReloadFailed(String),
}

/// The code on screen and what is being built in the background: the
/// panel's recompiles and the file watcher's reloads.
pub(super) struct Builds {
    pub(super) compiled: CompiledScene,
    /// A compile or reload is running in the background.
    pub(super) compiling: bool,
    pub(super) tx: Sender<Built>,
    pub(super) rx: Receiver<Built>,
    pub(super) file_changes: Option<Receiver<()>>,
    pub(super) _watcher: Option<reload::Watcher>,
    /// The last compile's or reload's error, shown in the panel.
    pub(super) error: Option<String>,
    pub(super) reloads: u32,
    pub(super) frames_since_reload: u32,
}

/// Starts a reload when the scene's files changed.
pub(super) fn watch_files(r: &mut Running) {
    if let Some(rx) = &r.builds.file_changes {
        if rx.try_iter().count() > 0 {
            reload::rebuild(
                r.controls.scene.path.clone(),
                r.controls.scene.file.debug,
                r.builds.tx.clone(),
            );
            r.builds.compiling = true;
        }
    }
}

/// Compiles the panel's scene in the background where its code changed;
/// the old pipelines keep drawing until it is done.
pub(super) fn compile_if_changed(r: &mut Running) {
    if r.builds.compiling || CodeKey::of(&r.controls.scene, false) == r.builds.compiled.key {
        return;
    }
    r.builds.compiling = true;
    let scene = r.controls.scene.clone();
    let tx = r.builds.tx.clone();
    std::thread::spawn(move || {
        let result = CompiledScene::new(&scene).map_err(|e| format!("{e:#}"));
        let _ = tx.send(Built::Code(result));
    });
}

/// Swaps in what background compiles and reloads finished.
pub(super) fn take_builds(r: &mut Running) -> Result<()> {
    while let Ok(built) = r.builds.rx.try_recv() {
        r.builds.compiling = false;
        match built {
            Built::Code(Ok(compiled)) => {
                r.builds.compiled = compiled;
                r.builds.error = None;
                remake_renderer(r)?;
            }
            Built::Code(Err(e)) => r.builds.error = Some(e),
            Built::Reloaded(scene, compiled) => {
                log::info!("reloaded {}", scene.path.display());
                r.controls.scene = *scene;
                r.controls.restock();
                r.builds.compiled = compiled;
                r.builds.error = None;
                r.builds.reloads += 1;
                r.builds.frames_since_reload = 0;
                remake_renderer(r)?;
            }
            Built::ReloadFailed(e) => {
                // The last good scene stays on screen.
                eprintln!("marcher: reload failed: {e}");
                r.builds.error = Some(e);
            }
        }
        // An edit made while compiling may need another compile.
        compile_if_changed(r);
    }
    Ok(())
}
