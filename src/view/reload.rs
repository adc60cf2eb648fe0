//! Hot reload: the scene file and its `Glsl` files are watched; a change is
//! reloaded and compiled in the background, and a broken edit reported
//! while the last good scene stays on screen.

use std::path::{Path, PathBuf};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::time::Duration;

use anyhow::{Context as _, Result};
use notify::RecursiveMode;
use notify_debouncer_full::{new_debouncer, DebounceEventResult};

use super::builds::Built;
use crate::render::CompiledScene;
use crate::scene::types::DebugView;
use crate::scene::Scene;

pub struct Watcher {
    _debouncer: notify_debouncer_full::Debouncer<
        notify::RecommendedWatcher,
        notify_debouncer_full::RecommendedCache,
    >,
}

impl Watcher {
    /// Watches the folders of the scene's files (editors often save by
    /// renaming a new file into place, which a watch on the file itself
    /// would lose) and reports changes to those files.
    pub fn new(scene: &Scene) -> Result<(Self, Receiver<()>)> {
        let mut files: Vec<PathBuf> = vec![absolute(&scene.path)];
        files.extend(scene.user_files.iter().map(|u| absolute(&u.resolved)));
        let (tx, rx) = channel();
        let watched = files.clone();
        let mut debouncer = new_debouncer(
            Duration::from_millis(150),
            None,
            move |res: DebounceEventResult| {
                if let Ok(events) = res {
                    if events.iter().any(|e| {
                        e.paths
                            .iter()
                            .any(|p| watched.iter().any(|w| same_file(p, w)))
                    }) {
                        let _ = tx.send(());
                    }
                }
            },
        )
        .context("starting the file watcher")?;
        let mut dirs: Vec<PathBuf> = files
            .iter()
            .filter_map(|f| f.parent().map(Path::to_path_buf))
            .collect();
        dirs.sort();
        dirs.dedup();
        for d in dirs {
            debouncer
                .watch(&d, RecursiveMode::NonRecursive)
                .with_context(|| format!("watching {}", d.display()))?;
        }
        Ok((
            Self {
                _debouncer: debouncer,
            },
            rx,
        ))
    }
}

fn absolute(p: &Path) -> PathBuf {
    std::fs::canonicalize(p).unwrap_or_else(|_| {
        std::env::current_dir()
            .map(|d| d.join(p))
            .unwrap_or(p.to_path_buf())
    })
}

fn same_file(a: &Path, b: &Path) -> bool {
    a == b || absolute(a) == *b
}

/// Reloads and compiles the scene in the background, with the viewer's
/// debug view (which is the viewer's, not the file's).
pub fn rebuild(path: PathBuf, debug: Option<DebugView>, tx: Sender<Built>) {
    std::thread::spawn(move || {
        let built = match Scene::load(&path) {
            Err(e) => Built::ReloadFailed(e.to_string()),
            Ok(mut scene) => {
                for note in &scene.notes {
                    log::warn!("{note}");
                }
                scene.file.debug = debug;
                match CompiledScene::new(&scene) {
                    Ok(compiled) => Built::Reloaded(Box::new(scene), compiled),
                    Err(e) => Built::ReloadFailed(format!("{e:#}")),
                }
            }
        };
        let _ = tx.send(built);
    });
}
