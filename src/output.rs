//! Writing images: never over an existing file unless asked (and never
//! over anything but a regular file, even then), always through a
//! temporary file in the same folder that is written, flushed and synced
//! before it is renamed into place, so a failure (a full disk, an
//! interruption, a crash) leaves no partial PNG under the final name.
//! A temporary file is locked (`flock`) by the process writing it for as
//! long as it writes, so the next run over the folder removes the ones
//! nobody holds (a killed run's) and never a live one, whatever PID
//! namespace or host the writer is in (a container, a pod sharing a
//! volume, another machine on a shared folder).

use std::fs::Permissions;
use std::io::Write as _;
use std::os::unix::fs::PermissionsExt as _;
use std::path::{Path, PathBuf};

use anyhow::{Context as _, Result};

use crate::error::bad_input;

/// Temporary files are `.marcher-PID-RANDOM.part` (the PID for a person
/// looking; the lock says whether the writer lives).
const TEMP_PREFIX: &str = ".marcher-";
const TEMP_SUFFIX: &str = ".part";
/// A temporary file's first name, before its lock is taken: renamed to
/// the `.part` name once locked, so no `.part` file is ever unlocked
/// while its writer lives.
const UNLOCKED_PREFIX: &str = ".marcher-new-";
/// How old an unlocked first name must be to count as left over (it
/// lives microseconds).
const UNLOCKED_STALE: std::time::Duration = std::time::Duration::from_secs(60);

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
pub fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

fn exists_error(path: &Path) -> anyhow::Error {
    bad_input(format!(
        "`{}` exists; pass --force to overwrite it",
        path.display()
    ))
}

/// What is at `path` now, if anything, refusing whatever marcher must not
/// replace: a folder, or anything else that is not a regular file (a
/// symbolic link, a FIFO, a device), whatever `force` says.
fn check_target(path: &Path, force: bool) -> Result<()> {
    let meta = match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => {
            return Err(bad_input(format!(
                "cannot look at the output `{}`: {e}",
                path.display()
            )))
        }
        Ok(m) => m,
    };
    let kind = meta.file_type();
    if kind.is_dir() {
        return Err(bad_input(format!(
            "the output `{}` is a folder; give a file name such as `{}`",
            path.display(),
            path.join("frame.png").display()
        )));
    }
    if !kind.is_file() {
        let what = if kind.is_symlink() {
            "a symbolic link"
        } else {
            "not a regular file (a FIFO, socket or device)"
        };
        return Err(bad_input(format!(
            "the output `{}` is {what}; marcher replaces only regular files, even with --force",
            path.display()
        )));
    }
    if !force {
        return Err(exists_error(path));
    }
    Ok(())
}

/// Checks, before any rendering, that `path` can be written: its folder
/// exists, it is not a folder or other non-regular file, and it does not
/// exist unless `force`.
pub fn check_writable(path: &Path, force: bool) -> Result<()> {
    names_a_file(path)?;
    let folder = folder_of(path);
    match std::fs::metadata(folder) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => {
            return Err(bad_input(format!(
                "the output `{}` is inside `{}`, which is a file, not a folder",
                path.display(),
                folder.display()
            )))
        }
        Err(_) => {
            return Err(bad_input(format!(
                "the output folder `{}` does not exist",
                folder.display()
            )))
        }
    }
    check_target(path, force)
}

/// Refuses an output that names a folder rather than a file: one that
/// ends in `/` (or `/.`, `..`), or names nothing.
fn names_a_file(path: &Path) -> Result<()> {
    use std::os::unix::ffi::OsStrExt as _;
    let bytes = path.as_os_str().as_bytes();
    let folder_like = bytes.ends_with(b"/") || bytes.ends_with(b"/.") || bytes == b".";
    if folder_like || path.file_name().is_none() {
        let base = path.to_string_lossy();
        let base = base.trim_end_matches(['/', '.']);
        let example = if base.is_empty() {
            "frame.png".to_string()
        } else {
            format!("{base}/frame.png")
        };
        return Err(bad_input(format!(
            "the output `{}` names a folder, not a file; give a file name such as `{example}`",
            path.display()
        )));
    }
    Ok(())
}

/// The early check of a sequence of `count` frames named after `base`, of
/// which this job `takes` some (a shard's): the folder can be written and
/// no file of a frame it takes exists (unless `force`, and then only
/// regular files). It lists the folder once rather than looking up every
/// name, so a sequence of billions of frames is checked as fast as one of
/// three. Returns the frames it takes whose files are there, in order (a
/// resumed sequence keeps the whole ones).
pub fn check_sequence_writable(
    base: &Path,
    count: u32,
    takes: impl Fn(u32) -> bool,
    force: bool,
) -> Result<Vec<u32>> {
    names_a_file(base)?;
    check_frames_writable(|i| sequence_path(base, i), count, takes, force)
}

/// As `check_sequence_writable`, for the files `name_of` gives each frame
/// (a frame's PNG, or one of its compositing passes, `NAME_0007.depth.exr`):
/// each must hold its index as `_0000` does in frame 0's.
pub fn check_frames_writable(
    name_of: impl Fn(u32) -> PathBuf,
    count: u32,
    takes: impl Fn(u32) -> bool,
    force: bool,
) -> Result<Vec<u32>> {
    let first = name_of(0);
    check_writable(&first, force || !takes(0))?;
    let folder = folder_of(&first);
    let name0 = first
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or_default()
        .to_string();
    // `stem_0000.ext`: what comes before and after the number.
    let Some(at) = name0.rfind("_0000") else {
        return Ok(vec![]);
    };
    let (head, tail) = (&name0[..at + 1], &name0[at + 5..]);
    let entries = std::fs::read_dir(folder).map_err(|e| {
        bad_input(format!(
            "cannot list the output folder `{}`: {e}",
            folder.display()
        ))
    })?;
    let mut found: Vec<(u32, PathBuf)> = Vec::new();
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(name) = name.to_str() else { continue };
        let Some(digits) = name
            .strip_prefix(head)
            .and_then(|r| r.strip_suffix(tail))
            .filter(|d| d.len() >= 4 && d.bytes().all(|b| b.is_ascii_digit()))
        else {
            continue;
        };
        // Only the name marcher would write for that index (`_00007` is not
        // frame 7's).
        if let Ok(i) = digits.parse::<u64>() {
            if i < u64::from(count)
                && takes(i as u32)
                && name_of(i as u32).file_name() == Some(e.file_name().as_os_str())
            {
                found.push((i as u32, e.path()));
            }
        }
    }
    found.sort();
    for (_, path) in &found {
        check_target(path, force)?;
    }
    Ok(found.into_iter().map(|(i, _)| i).collect())
}

/// Whether a temporary file is left over: nobody holds its lock (its
/// writer is gone, in whatever namespace or host it ran), or it is a first
/// name older than a minute.
fn left_over(path: &Path, name: &str) -> bool {
    if name.starts_with(UNLOCKED_PREFIX) {
        return std::fs::metadata(path)
            .and_then(|m| m.modified())
            .is_ok_and(|t| t.elapsed().is_ok_and(|age| age > UNLOCKED_STALE));
    }
    // Opening does not wait (the file is regular: checked by the caller);
    // the lock is tried, not waited for, and let go when `file` closes.
    let Ok(file) = std::fs::File::open(path) else {
        return false;
    };
    file.try_lock().is_ok()
}

/// Removes the temporary files that runs killed before they could clean
/// up left in `folder` (those whose lock nobody holds), and says how many.
pub fn remove_stale_temporaries(folder: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(folder) else {
        return 0;
    };
    let mut removed = 0;
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(name) = name.to_str() else { continue };
        if !(name.starts_with(TEMP_PREFIX) && name.ends_with(TEMP_SUFFIX)) {
            continue;
        }
        let regular = e.file_type().is_ok_and(|t| t.is_file());
        if regular && left_over(&e.path(), name) {
            match std::fs::remove_file(e.path()) {
                Ok(()) => removed += 1,
                Err(err) => {
                    log::warn!("cannot remove the leftover `{}`: {err}", e.path().display())
                }
            }
        }
    }
    if removed > 0 {
        log::warn!(
            "removed {removed} temporary file(s) that an interrupted run left in `{}`",
            folder.display()
        );
    }
    removed
}

/// A file being written: a temporary file beside its final name, which
/// `commit` syncs and renames into place. Dropped uncommitted (an error,
/// an interruption), it removes the temporary file and leaves nothing.
/// For files written over time (a clip's frames, a poster's rows).
pub struct Pending {
    path: PathBuf,
    force: bool,
    temp: tempfile::NamedTempFile,
}

impl Pending {
    /// Starts writing `path` (checked: see `check_target`).
    pub fn new(path: &Path, force: bool) -> Result<Self> {
        check_target(path, force)?;
        let folder = folder_of(path);
        let creating = || format!("creating a temporary file in `{}`", folder.display());
        let fresh = tempfile::Builder::new()
            .prefix(UNLOCKED_PREFIX)
            .suffix(TEMP_SUFFIX)
            // The mode any other tool gives a new file: 0666 less the umask.
            .permissions(Permissions::from_mode(0o666))
            .tempfile_in(folder)
            .with_context(creating)?;
        // Locked for as long as this process writes it (the lock goes with
        // the file's last descriptor), then given its `.part` name.
        fresh.as_file().try_lock().with_context(creating)?;
        let named = tempfile::Builder::new()
            .prefix(&format!("{TEMP_PREFIX}{}-", std::process::id()))
            .suffix(TEMP_SUFFIX)
            .make_in(folder, |name| {
                // Never over another file: a link, then the first name gone.
                std::fs::hard_link(fresh.path(), name)
            })
            .with_context(creating)?;
        let (file, first) = fresh.into_parts();
        drop(first); // removes the first name; the `.part` one stays
        let (_, part) = named.into_parts();
        let temp = tempfile::NamedTempFile::from_parts(file, part);
        Ok(Self {
            path: path.to_path_buf(),
            force,
            temp,
        })
    }

    /// The temporary file, to write to.
    pub fn file(&self) -> &std::fs::File {
        self.temp.as_file()
    }

    /// The temporary file's path (for a program that writes it itself).
    pub fn temp_path(&self) -> &Path {
        self.temp.path()
    }

    /// "writing `path`", for errors.
    pub fn writing(&self) -> String {
        format!("writing `{}`", self.path.display())
    }

    /// Syncs the temporary file and renames it into place; the folder is
    /// synced after the rename. Whatever appeared under the final name
    /// since the early check is kept (without `force`), and is never
    /// replaced unless it is a regular file.
    pub fn commit(mut self) -> Result<()> {
        let writing = self.writing();
        self.temp
            .as_file_mut()
            .sync_all()
            .with_context(|| writing.clone())?;
        check_target(&self.path, self.force)?;
        // The temporary file is removed if persisting fails.
        let persisted = if self.force {
            self.temp.persist(&self.path).map(|_| ())
        } else {
            self.temp.persist_noclobber(&self.path).map(|_| ())
        };
        persisted.map_err(|e| {
            if e.error.kind() == std::io::ErrorKind::AlreadyExists {
                exists_error(&self.path)
            } else {
                anyhow::Error::new(e.error).context(writing)
            }
        })?;
        // The rename itself is durable once the folder is synced.
        if let Ok(dir) = std::fs::File::open(folder_of(&self.path)) {
            let _ = dir.sync_all();
        }
        Ok(())
    }
}

/// Writes `bytes` (produced by `encode` into a writer) to `path` through a
/// `Pending` file: on any error nothing is left under the final name that
/// was not there before, and no temporary file.
pub fn write_atomically(
    path: &Path,
    force: bool,
    encode: impl FnOnce(&mut std::io::BufWriter<&std::fs::File>) -> Result<()>,
) -> Result<()> {
    let pending = Pending::new(path, force)?;
    {
        let mut w = std::io::BufWriter::new(pending.file());
        encode(&mut w).with_context(|| pending.writing())?;
        // A BufWriter dropped unflushed would lose its last write error.
        w.flush().with_context(|| pending.writing())?;
    }
    pending.commit()
}

/// Whether `path` holds a whole PNG of `width` x `height` (a finished
/// frame a resumed sequence keeps); `Err` says why a file there is not
/// one of this sequence's frames.
pub fn complete_png(path: &Path, width: u32, height: u32) -> Result<bool, String> {
    if !path.exists() {
        return Ok(false);
    }
    // The size from the header first: a frame of another size is refused
    // without decoding what it claims.
    let (w, h) = image_size(path)?;
    if (w, h) != (width, height) {
        return Err(format!(
            "`{}` is {w}x{h}, not {width}x{height}",
            path.display()
        ));
    }
    image::open(path).map_err(|e| format!("`{}` is not a whole PNG: {e}", path.display()))?;
    Ok(true)
}

/// An image's size, read from its header alone.
pub fn image_size(path: &Path) -> Result<(u32, u32), String> {
    image::ImageReader::open(path)
        .and_then(|r| r.with_guessed_format())
        .map_err(|e| format!("`{}`: {e}", path.display()))?
        .into_dimensions()
        .map_err(|e| format!("`{}` is not a whole PNG: {e}", path.display()))
}

/// Encodes RGBA8 pixels as PNG and moves the file into place.
pub fn write_png(path: &Path, width: u32, height: u32, rgba: &[u8], force: bool) -> Result<()> {
    let image = image::RgbaImage::from_raw(width, height, rgba.to_vec())
        .context("the pixel buffer does not match the image size")?;
    write_atomically(path, force, |w| {
        image
            .write_to(w, image::ImageFormat::Png)
            .context("encoding the PNG")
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

    #[test]
    fn only_regular_files_are_replaced_even_with_force() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("target.png");
        std::fs::write(&target, b"kept").unwrap();
        let link = dir.path().join("link.png");
        std::os::unix::fs::symlink(&target, &link).unwrap();
        let err = write_png(&link, 1, 1, &[1, 2, 3, 255], true).unwrap_err();
        assert!(format!("{err:#}").contains("symbolic link"), "{err:#}");
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read(&target).unwrap(), b"kept");
        assert!(check_writable(&link, true).is_err());
    }

    /// Liveness is the lock, not the PID in the name: a locked file stays
    /// whatever PID it names (a writer in another PID namespace or host),
    /// unlocked ones go even when they name a live PID (1, as a container
    /// runs marcher), and a first name stays while it is young.
    #[test]
    fn temporaries_nobody_holds_go_and_held_ones_stay() {
        let dir = tempfile::tempdir().unwrap();
        let path = |n: &str| dir.path().join(n);
        let dead = path(".marcher-4000000000-abc.png.part");
        let pid1 = path(".marcher-1-abc.png.part");
        let held = path(".marcher-4000000001-abc.png.part");
        let young = path(".marcher-new-abc.part");
        let other = path(".marcher-notes.txt");
        for p in [&dead, &pid1, &held, &young, &other] {
            std::fs::write(p, b"x").unwrap();
        }
        let holder = std::fs::File::open(&held).unwrap();
        holder.lock().unwrap();
        assert_eq!(remove_stale_temporaries(dir.path()), 2);
        assert!(!dead.exists() && !pid1.exists());
        assert!(held.exists() && young.exists() && other.exists());
        drop(holder);
        assert_eq!(remove_stale_temporaries(dir.path()), 1);
        assert!(!held.exists());
    }

    /// A file being written is locked under its `.part` name from the
    /// start, and nothing else is left beside it.
    #[test]
    fn a_pending_file_is_locked_under_its_part_name() {
        let dir = tempfile::tempdir().unwrap();
        let pending = Pending::new(&dir.path().join("f.png"), false).unwrap();
        let names: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
        assert!(names[0].starts_with(".marcher-") && names[0].ends_with(".part"));
        assert!(!names[0].starts_with(".marcher-new-"));
        let other = std::fs::File::open(pending.temp_path()).unwrap();
        assert!(other.try_lock().is_err(), "not locked");
        assert_eq!(remove_stale_temporaries(dir.path()), 0);
        let mut f = pending.file();
        f.write_all(b"data").unwrap();
        pending.commit().unwrap();
        assert_eq!(std::fs::read(dir.path().join("f.png")).unwrap(), b"data");
    }
}
