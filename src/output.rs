//! Writing images: never over an existing file unless asked, and always
//! through a temporary file in the same folder renamed into place, so a
//! failure leaves no partial PNG behind.

use std::path::{Path, PathBuf};

use anyhow::{Context as _, Result};

use crate::error::bad_input;

/// Where frame `index` of a sequence goes: `dir/name.png` becomes
/// `dir/name_0007.png`.
pub fn sequence_path(base: &Path, index: u32) -> PathBuf {
    let stem = base
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "frame".into());
    let ext = base
        .extension()
        .map(|e| e.to_string_lossy().into_owned())
        .unwrap_or_else(|| "png".into());
    base.with_file_name(format!("{stem}_{index:04}.{ext}"))
}

/// The folder a path will be written into ("" means the current one).
fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Checks, before any rendering, that `path` can be written: its folder
/// exists, it is not a folder itself, and it does not exist unless `force`.
pub fn check_writable(path: &Path, force: bool) -> Result<()> {
    if path.file_name().is_none() {
        return Err(bad_input(format!(
            "the output `{}` names no file",
            path.display()
        )));
    }
    let folder = folder_of(path);
    if !folder.is_dir() {
        return Err(bad_input(format!(
            "the output folder `{}` does not exist",
            folder.display()
        )));
    }
    if path.is_dir() {
        return Err(bad_input(format!(
            "the output `{}` is a folder; give a file name such as `{}`",
            path.display(),
            path.join("frame.png").display()
        )));
    }
    if !force && path.exists() {
        return Err(bad_input(format!(
            "`{}` exists; pass --force to overwrite it",
            path.display()
        )));
    }
    Ok(())
}

/// Encodes RGBA8 pixels as PNG and moves the file into place.
pub fn write_png(path: &Path, width: u32, height: u32, rgba: &[u8], force: bool) -> Result<()> {
    let image = image::RgbaImage::from_raw(width, height, rgba.to_vec())
        .context("the pixel buffer does not match the image size")?;
    let folder = folder_of(path);
    let temp = tempfile::Builder::new()
        .prefix(".marcher-")
        .suffix(".png.part")
        .tempfile_in(folder)
        .with_context(|| format!("creating a temporary file in `{}`", folder.display()))?;
    image
        .write_to(
            &mut std::io::BufWriter::new(temp.as_file()),
            image::ImageFormat::Png,
        )
        .with_context(|| format!("encoding `{}`", path.display()))?;
    temp.as_file()
        .sync_all()
        .with_context(|| format!("writing `{}`", path.display()))?;
    // The temporary file is removed if persisting fails.
    let persisted = if force {
        temp.persist(path).map(|_| ())
    } else {
        temp.persist_noclobber(path).map(|_| ())
    };
    persisted.map_err(|e| {
        if e.error.kind() == std::io::ErrorKind::AlreadyExists {
            bad_input(format!(
                "`{}` exists; pass --force to overwrite it",
                path.display()
            ))
        } else {
            anyhow::Error::new(e.error).context(format!("writing `{}`", path.display()))
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sequence_names_are_numbered_beside_the_base() {
        assert_eq!(
            sequence_path(Path::new("out/seed.png"), 7),
            PathBuf::from("out/seed_0007.png")
        );
        assert_eq!(
            sequence_path(Path::new("frame.png"), 0),
            PathBuf::from("frame_0000.png")
        );
    }

    #[test]
    fn no_overwrite_without_force_and_no_leftovers() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.png");
        write_png(&path, 1, 1, &[1, 2, 3, 255], false).unwrap();
        let err = write_png(&path, 1, 1, &[9, 9, 9, 255], false).unwrap_err();
        assert!(format!("{err:#}").contains("--force"), "{err:#}");
        // The first image is intact and no temporary file is left.
        let kept = image::open(&path).unwrap().to_rgba8();
        assert_eq!(kept.as_raw(), &[1, 2, 3, 255]);
        write_png(&path, 1, 1, &[9, 9, 9, 255], true).unwrap();
        assert_eq!(
            image::open(&path).unwrap().to_rgba8().as_raw(),
            &[9, 9, 9, 255]
        );
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(names.len(), 1, "temporary files left behind");
    }
}
