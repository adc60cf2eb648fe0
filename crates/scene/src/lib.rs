//! Scenes: read from a RON file (`source`, `parse`, into `types`), checked
//! (`validate`), lowered (`lower`: definitions and colours in place) and
//! turned into GLSL (`codegen`, with the deformations' Lipschitz bounds from
//! `lipschitz`); `bounds` gives each node's box, `regions` the fast method's
//! top-level regions, `frame` the camera-relative marching frame, `motion`
//! where what moves is at a time. Nothing here knows of the GPU but the
//! interface it shares with the shaders (`marcher_interface`).

pub mod bounds;
pub mod codegen;
pub mod error;
pub mod examples;
pub mod frame;
pub mod lipschitz;
pub mod lower;
pub mod motion;
pub mod parse;
pub mod regions;
pub mod source;
pub mod tuned;
pub mod types;
pub mod user_glsl;
pub mod validate;

use std::path::{Path, PathBuf};

pub use error::SceneError;
pub use types::SceneFile;

use marcher_interface::shaders as shader;
use types::{Effect, EffectKind};

/// The seed scene, also the default of every command.
pub const SEED_SOURCE: &str = include_str!("../../../scenes/seed.ron");

/// A shader that did not compile for a scene. An error inside a user's
/// `Glsl` file is the user's to fix; any other is marcher's own bug.
#[derive(Debug, Clone)]
pub struct CompileError {
    pub message: String,
    pub in_user_file: bool,
}

impl std::fmt::Display for CompileError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for CompileError {}

/// A parsed, checked scene with the sources its shaders need.
#[derive(Clone, Debug)]
pub struct Scene {
    pub file: SceneFile,
    /// Where it was read from (`<seed>` for the built-in one).
    pub path: PathBuf,
    /// Its text as read (what a tuned scene is written back into).
    pub source: String,
    /// The `Glsl` nodes' files, each once however many nodes use it.
    pub user_files: Vec<UserFile>,
    /// For each `Glsl` node in pre-order, its file's index in `user_files`.
    pub user_nodes: Vec<usize>,
    /// What validation found valid but worth saying, each at its node
    /// (`render` and `view` print them as warnings).
    pub notes: Vec<SceneError>,
}

/// A `Glsl` file as the scene uses it.
#[derive(Clone, Debug)]
pub struct UserFile {
    /// The path as the scene file writes it.
    pub written: PathBuf,
    /// Where it was read from.
    pub resolved: PathBuf,
    /// Its text as read.
    pub source: String,
    /// Its text confined and renamed for its index (`user_glsl`).
    pub confined: String,
}

impl Scene {
    /// The built-in seed scene.
    pub fn seed() -> Self {
        Self::from_source(SEED_SOURCE, Path::new("scenes/seed.ron"))
            .expect("the built-in seed scene is valid")
    }

    /// The scene a command names, or the seed scene.
    pub fn load_or_seed(path: Option<&Path>) -> Result<Self, SceneError> {
        match path {
            None => Ok(Self::seed()),
            Some(p) => Self::load(p),
        }
    }

    /// Reads and checks a scene file.
    pub fn load(path: &Path) -> Result<Self, SceneError> {
        let source =
            source::read_text(path, "scene file", source::MAX_SCENE_BYTES).map_err(|e| {
                SceneError {
                    file: path.to_path_buf(),
                    line: e.line,
                    col: e.col,
                    message: e.message,
                }
            })?;
        Self::from_source(&source, path)
    }

    /// Parses and checks scene text; `path` names it in errors and is where
    /// `Glsl` files are looked up from.
    pub fn from_source(source: &str, path: &Path) -> Result<Self, SceneError> {
        let mut file = parse::parse(source, path)?;
        let notes = validate::validate(&file, source, path)?;
        lower::expand_refs(&mut file, source, path)?;
        validate::moving_tree(&file, source, path)?;
        // A scene named without a folder is in the current one (an empty
        // folder would not canonicalize, and the symbolic-link rule needs it).
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        let mut user_files: Vec<UserFile> = Vec::new();
        let mut user_nodes = Vec::new();
        let mut error = None;
        file.root.walk(&mut |node| {
            let types::Node::Glsl { file: f, .. } = node else {
                return;
            };
            if error.is_some() {
                return;
            }
            match user_file(source, path, dir, f, &user_files) {
                Ok(Known(i)) => user_nodes.push(i),
                Ok(New(u)) => {
                    user_nodes.push(user_files.len());
                    user_files.push(*u);
                }
                Err(e) => error = Some(e),
            }
        });
        if let Some(e) = error {
            return Err(e);
        }
        Ok(Self {
            file,
            path: path.to_path_buf(),
            source: source.to_string(),
            user_files,
            user_nodes,
            notes,
        })
    }

    fn material_index(&self, name: &str) -> usize {
        self.file
            .materials
            .keys()
            .position(|k| k == name)
            .expect("validated: every material name exists")
    }

    /// The generated `scene.glsl` and the user files it includes.
    pub fn generate(&self) -> codegen::Generated {
        let sources: Vec<String> = self.user_files.iter().map(|u| u.confined.clone()).collect();
        codegen::generate(&codegen::Inputs {
            scene: &self.file,
            material_index: &|n| self.material_index(n),
            user_sources: &sources,
            user_nodes: &self.user_nodes,
        })
    }

    /// Compiles one of the scene-dependent shaders (a pass's `.comp`, or
    /// `probe.comp`) for this scene. A compile error inside a user's file
    /// is reported against that file and line.
    pub fn compile(
        &self,
        shader_name: &str,
        defines: &[(&str, &str)],
    ) -> Result<Vec<u32>, CompileError> {
        let generated = self.generate();
        let mut extra = generated.user_files.clone();
        extra.push(("scene.glsl".into(), generated.source));
        let source = shader::source(shader_name).ok_or_else(|| CompileError {
            message: format!("no shader named {shader_name}"),
            in_user_file: false,
        })?;
        shader::compile(shader_name, source, &extra, defines).map_err(|message| {
            // The user's files were checked on their own, so an error in
            // one is unexpected; it is still reported in the user's terms.
            for (i, u) in self.user_files.iter().enumerate() {
                let tag = format!("{}:", user_glsl::include_name(i));
                if message.contains(&tag) {
                    let e = user_glsl::located(&u.source, &message, i);
                    return CompileError {
                        message: format!(
                            "{}:{}:{}: {}",
                            u.resolved.display(),
                            e.line,
                            e.col,
                            e.message
                        ),
                        in_user_file: true,
                    };
                }
            }
            CompileError {
                message: message.trim().replace('\n', "; "),
                in_user_file: false,
            }
        })
    }

    /// Whether the picture changes with time: something of the file moves
    /// (`motion::moves`) or a `Glsl` file reads `iTime`.
    pub fn moves(&self) -> bool {
        motion::moves(&self.file) || !self.time_readers().is_empty()
    }

    /// The `Glsl` files that read the time, as the scene writes them.
    pub fn time_readers(&self) -> Vec<&Path> {
        self.user_files
            .iter()
            .filter(|u| user_glsl::reads_time(&u.confined))
            .map(|u| u.written.as_path())
            .collect()
    }

    /// Samples per pixel: anti-aliasing's at each of motion blur's times
    /// (1 without either effect). Each runs every pass once.
    pub fn samples(&self) -> u32 {
        let aa = self
            .file
            .effects
            .iter()
            .find_map(|e| match e {
                Effect::AntiAliasing { samples } => Some(*samples),
                _ => None,
            })
            .unwrap_or(1);
        let lens = self
            .file
            .effects
            .iter()
            .find_map(|e| match e {
                Effect::DepthOfField { samples, .. } => Some(*samples),
                _ => None,
            })
            .unwrap_or(1);
        aa * lens * self.shutter_times(0.0).len() as u32
    }

    /// How many times each pixel's rays are counted in a frame's tally
    /// (`Tally`): once for each of motion blur's times.
    pub fn tally_times(&self) -> u64 {
        self.shutter_times(0.0).len() as u64
    }

    /// The motion blur the scene lists, as (shutter seconds, samples).
    pub fn motion_blur(&self) -> Option<(f32, u32)> {
        self.file.effects.iter().find_map(|e| match e {
            Effect::MotionBlur { shutter, samples } => Some((*shutter, *samples)),
            _ => None,
        })
    }

    /// The times a frame at `t` is made of: `t` alone, or with motion blur
    /// the middles of `samples` equal parts of the shutter centred on `t`
    /// (stratified, each part's middle: the same times every frame, so a
    /// still scene is unchanged and a clip does not flicker).
    pub fn shutter_times(&self, t: f32) -> Vec<f32> {
        match self.motion_blur() {
            None => vec![t],
            Some((shutter, n)) => (0..n)
                .map(|i| {
                    let u = (f64::from(i) + 0.5) / f64::from(n) - 0.5;
                    (f64::from(t) + u * f64::from(shutter)) as f32
                })
                .collect(),
        }
    }

    /// Gives every material some reflectivity where none has any, so that
    /// switching reflections on shows them (the viewer's panel does this).
    pub fn make_reflective(&mut self) {
        let materials = &mut self.file.materials;
        if materials.values().all(|m| m.reflectivity == 0.0) {
            for m in materials.values_mut() {
                m.reflectivity = 0.3;
            }
        }
    }

    /// Whether the scene lists an effect.
    pub fn has_effect(&self, kind: EffectKind) -> bool {
        self.file.effects.iter().any(|e| e.kind() == kind)
    }

    /// The same scene without an effect.
    pub fn without_effect(&self, kind: EffectKind) -> Self {
        let mut s = self.clone();
        s.file.effects.retain(|e| e.kind() != kind);
        s
    }

    /// The camera's view at time `t`.
    pub fn view(&self, t: f32) -> motion::View {
        motion::view(&self.file.camera, t)
    }
}

/// A `Glsl` node's file: one the scene already uses, or a new one.
enum Found {
    Known(usize),
    New(Box<UserFile>),
}
use Found::{Known, New};

/// Reads, confines and checks the file a `Glsl` node names (`written`,
/// relative to `dir`), unless the scene already uses it. Errors inside the
/// file are located in it; errors about the whole file, at its name in
/// the scene text.
fn user_file(
    scene_text: &str,
    scene_path: &Path,
    dir: &Path,
    written: &Path,
    known: &[UserFile],
) -> Result<Found, SceneError> {
    let at_name = |message: String| {
        let (line, col) =
            parse::string_position(scene_text, &written.to_string_lossy(), 0).unwrap_or((1, 1));
        SceneError {
            file: scene_path.to_path_buf(),
            line,
            col,
            message: format!(
                "Glsl: `{}`: {message}",
                source::shown(&written.display().to_string())
            ),
        }
    };
    let mut resolved = confined_path(dir, written).map_err(at_name)?;
    // Not in the scene's folder: the folders named with --glsl-path, in
    // their order, under the same rules.
    if !resolved.exists() {
        for folder in glsl_folders() {
            if let Ok(there) = confined_path(folder, written) {
                if there.exists() {
                    resolved = there;
                    break;
                }
            }
        }
    }
    let same = |a: &Path, b: &Path| match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    };
    if let Some(i) = known.iter().position(|u| same(&u.resolved, &resolved)) {
        return Ok(Known(i));
    }
    let index = known.len();
    let read = source::read_text(&resolved, "Glsl file", source::MAX_GLSL_BYTES)
        .and_then(|text| match source::non_ascii(&text) {
            Some(e) => Err(e),
            None => Ok(text),
        })
        .and_then(|text| {
            let confined = user_glsl::confine(&text, index)?;
            user_glsl::check(&text, &confined, index)?;
            Ok((text, confined))
        });
    match read {
        Ok((text, confined)) => Ok(New(Box::new(UserFile {
            written: written.to_path_buf(),
            resolved,
            source: text,
            confined: confined.text,
        }))),
        Err(e) if e.line > 0 => Err(SceneError {
            file: resolved,
            line: e.line,
            col: e.col,
            message: e.message,
        }),
        Err(e) => Err(at_name(e.message)),
    }
}

/// The folders the user named for `Glsl` files besides each scene's own
/// (`--glsl-path`), set once before any scene loads.
static GLSL_FOLDERS: std::sync::OnceLock<Vec<PathBuf>> = std::sync::OnceLock::new();

/// Names the folders searched, after a scene's own, for its `Glsl` files;
/// the first call wins.
pub fn set_glsl_folders(folders: Vec<PathBuf>) {
    let _ = GLSL_FOLDERS.set(folders);
}

fn glsl_folders() -> &'static [PathBuf] {
    GLSL_FOLDERS.get().map_or(&[], Vec::as_slice)
}

/// Where a `Glsl` node's file is: `written` inside the scene's folder
/// `dir`. A scene from someone else may not read outside its own folder,
/// nor anything there but GLSL: the name is relative, has no `..`, ends in
/// `.glsl`, and does not lead out of the folder through a symbolic link.
fn confined_path(dir: &Path, written: &Path) -> Result<PathBuf, String> {
    use std::path::Component;
    if written.as_os_str().is_empty() {
        return Err("the file's name is empty".into());
    }
    for part in written.components() {
        match part {
            Component::Normal(_) | Component::CurDir => {}
            Component::ParentDir => {
                return Err(
                    "a Glsl file is named inside the scene's folder, without `..`: a scene \
                     may not read outside its own folder"
                        .into(),
                )
            }
            Component::RootDir | Component::Prefix(_) => {
                return Err(
                    "a Glsl file is named relative to the scene's folder, not by an absolute \
                     path: a scene may not read outside its own folder"
                        .into(),
                )
            }
        }
    }
    if written.extension().is_none_or(|e| e != "glsl") {
        return Err("a Glsl node's file is a `.glsl` file".into());
    }
    let resolved = dir.join(written);
    // Through symbolic links: where the file really is must be inside
    // where the folder really is (a missing file is said by the read).
    if resolved.symlink_metadata().is_ok() {
        let out = match (resolved.canonicalize(), dir.canonicalize()) {
            (Ok(real), Ok(folder)) => !real.starts_with(&folder),
            // There but not to be followed (a dangling or looping link, a
            // folder that cannot be resolved): not read.
            _ => true,
        };
        if out {
            return Err(
                "a symbolic link leads out of the scene's folder: a scene may not read outside \
                 its own folder"
                    .into(),
            );
        }
    }
    Ok(resolved)
}
