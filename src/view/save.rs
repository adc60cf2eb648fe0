//! The save key (Ctrl+S): the scene as tuned in the viewer, written to a
//! new file beside it (`<name>-tuned.ron`, then `-tuned-2`, ...), never
//! over one that exists. The file's own text is kept and each setting the
//! panel changed is written in its place (`scene::tuned`); a camera that
//! was flown or orbited is written as the `LookAt` of the view on screen.

use std::ffi::OsString;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _, Result};

use crate::scene::motion::View;
use crate::scene::Scene;

/// How many numbered names are tried before giving up.
const MAX_TRIES: u32 = 1000;

/// Writes `scene` with `view` as its camera (`None`: the scene's own);
/// `builtin` scenes (no file named) are written in the current folder.
/// Returns the path written.
pub fn save_tuned(scene: &Scene, view: Option<View>, builtin: bool) -> Result<PathBuf> {
    let mut file = scene.file.clone();
    if let Some(v) = view {
        file.camera = v.to_look_at();
    }
    let text = crate::scene::tuned::tuned_source(&scene.source, &scene.path, &file)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let folder = if builtin {
        Path::new(".")
    } else {
        crate::output::folder_of(&scene.path)
    };
    let stem = base_stem(&scene.path);
    let named = |n: u32| {
        let mut name = stem.clone();
        name.push(if n == 1 {
            "-tuned.ron".to_string()
        } else {
            format!("-tuned-{n}.ron")
        });
        name
    };
    // Read as the new file will be, once (its `Glsl` files are looked up
    // from its folder, the same whichever name it gets).
    Scene::from_source(&text, &folder.join(named(1)))
        .map_err(|e| anyhow::anyhow!("the tuned scene does not read back (marcher's bug): {e}"))?;
    for n in 1..=MAX_TRIES {
        let path = folder.join(named(n));
        if path.symlink_metadata().is_ok() {
            continue;
        }
        match crate::output::write_atomically(&path, false, |w| {
            w.write_all(text.as_bytes())?;
            Ok(())
        }) {
            Ok(()) => return Ok(path),
            // Taken since the look: the next name.
            Err(_) if path.symlink_metadata().is_ok() => continue,
            Err(e) => return Err(e).with_context(|| "saving the tuned scene".to_string()),
        }
    }
    bail!(
        "saving the tuned scene: `{}` to `{}` all exist in `{}`",
        named(1).to_string_lossy(),
        named(MAX_TRIES).to_string_lossy(),
        folder.display()
    )
}

/// The scene's file name without `.ron` and without the `-tuned` or
/// `-tuned-N` an earlier save gave it (a tuned scene saved again is the
/// next number, not `-tuned-tuned`).
fn base_stem(path: &Path) -> OsString {
    let Some(stem) = path.file_stem() else {
        return "scene".into();
    };
    // (A name that is not UTF-8 is kept as it is, its bytes and all.)
    if let Some(text) = stem.to_str() {
        if let Some(i) = text.rfind("-tuned") {
            let rest = &text[i + "-tuned".len()..];
            let numbered = rest
                .strip_prefix('-')
                .is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()));
            if i > 0 && (rest.is_empty() || numbered) {
                return text[..i].into();
            }
        }
    }
    stem.to_os_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tuned_scene_saved_again_takes_the_next_number() {
        use std::os::unix::ffi::OsStrExt as _;
        let odd = std::ffi::OsStr::from_bytes(b"caf\xe9-tuned-3.ron");
        assert_eq!(
            base_stem(Path::new(odd)),
            std::ffi::OsStr::from_bytes(b"caf\xe9-tuned-3")
        );
        assert_eq!(base_stem(Path::new("scenes/seed.ron")), "seed");
        assert_eq!(base_stem(Path::new("seed-tuned.ron")), "seed");
        assert_eq!(base_stem(Path::new("a/seed-tuned-12.ron")), "seed");
        assert_eq!(base_stem(Path::new("seed-tuned-x.ron")), "seed-tuned-x");
        assert_eq!(base_stem(Path::new("-tuned.ron")), "-tuned");
    }

    #[test]
    fn saves_go_to_new_names_and_never_over_a_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("ball.ron");
        let text = "Scene(\n    root: Sphere(radius: 1),\n)\n";
        std::fs::write(&path, text).unwrap();
        // Someone's file where the first save would go.
        std::fs::write(dir.path().join("ball-tuned.ron"), "mine").unwrap();
        let mut scene = Scene::load(&path).unwrap();
        scene.file.lighting.ambient = 0.5;
        let first = save_tuned(&scene, None, false).unwrap();
        assert_eq!(first, dir.path().join("ball-tuned-2.ron"));
        assert_eq!(
            std::fs::read_to_string(dir.path().join("ball-tuned.ron")).unwrap(),
            "mine"
        );
        let back = Scene::load(&first).unwrap();
        assert_eq!(back.file.lighting.ambient, 0.5);
        // The view written as a LookAt.
        let view = View::look_at(glam::DVec3::new(0.0, 1.0, 4.0), glam::DVec3::ZERO, 70.0);
        let second = save_tuned(&back, Some(view), false).unwrap();
        assert_eq!(second, dir.path().join("ball-tuned-3.ron"));
        let again = Scene::load(&second).unwrap();
        let crate::scene::types::Camera::LookAt { eye, fov, .. } = again.file.camera else {
            panic!("a LookAt: {:?}", again.file.camera)
        };
        assert_eq!((eye, fov), ([0.0, 1.0, 4.0], 70.0));
        assert_eq!(again.file.lighting.ambient, 0.5);
        // Nothing else left in the folder.
        let mut names: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(
            names,
            [
                "ball-tuned-2.ron",
                "ball-tuned-3.ron",
                "ball-tuned.ron",
                "ball.ron"
            ]
        );
    }
}
