//! What marcher guarantees about the files it writes, end to end: a full
//! disk is an error with nothing left behind, an interrupted sequence
//! leaves no temporary file (and a killed one's leftovers are removed by
//! the next run), `--force` replaces only regular files, and new files
//! follow the umask.

use crate::common;

use std::os::unix::fs::PermissionsExt as _;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::Duration;

fn marcher() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_marcher"));
    c.env("RUST_LOG", "warn").env("MARCHER_VALIDATION", "0");
    c
}

use common::{files_in as names, stderr};

fn temporaries(dir: &Path) -> Vec<String> {
    names(dir)
        .into_iter()
        .filter(|n| n.starts_with(".marcher-"))
        .collect()
}

fn render(args: &[&str], out: &Path) -> Output {
    marcher()
        .arg("render")
        .args(args)
        .arg("-o")
        .arg(out)
        .output()
        .unwrap()
}

/// A small tmpfs of our own, unmounted on drop. Mounting needs root (CI
/// runs as root); elsewhere the test fails saying so rather than passing.
struct SmallDisk {
    dir: tempfile::TempDir,
}

impl SmallDisk {
    fn new(size: &str) -> Self {
        let dir = tempfile::tempdir().unwrap();
        let o = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(dir.path())
            .output()
            .expect("mount (util-linux)");
        assert!(
            o.status.success(),
            "the full-disk test mounts a small tmpfs, which needs root: {}",
            stderr(&o)
        );
        Self { dir }
    }

    fn path(&self) -> &Path {
        self.dir.path()
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(self.dir.path()).status();
    }
}

/// A PNG that does not fit: exit 1 with one line naming the file and the
/// cause, nothing under the final name, no temporary file; a sequence
/// keeps the frames that fitted, each whole.
#[test]
fn a_full_disk_is_an_error_and_leaves_nothing_half_written() {
    let disk = SmallDisk::new("48k");
    let out = disk.path().join("big.png");
    let o = render(&["--width", "640", "--height", "360"], &out);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("big.png") && err.contains("No space left"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert_eq!(names(disk.path()), Vec::<String>::new());

    let base = disk.path().join("seq.png");
    let o = render(
        &["--width", "200", "--height", "112", "--frames", "6"],
        &base,
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("No space left"), "{err}");
    let left = names(disk.path());
    assert!(temporaries(disk.path()).is_empty(), "{left:?}");
    assert!(!left.is_empty() && left.len() < 6, "{left:?}");
    for n in &left {
        let img = image::open(disk.path().join(n)).unwrap_or_else(|e| panic!("{n}: {e}"));
        assert_eq!((img.width(), img.height()), (200, 112), "{n}");
    }
}

fn spawn_sequence(base: &Path, frames: u32) -> Child {
    marcher()
        .args(["render", "--width", "32", "--height", "18", "--frames"])
        .arg(frames.to_string())
        .arg("-o")
        .arg(base)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Ctrl-C at many points of a sequence: every run stops with exit 130 and
/// one line, every file left is a whole frame, and no temporary is left.
#[test]
fn interrupted_sequences_leave_no_temporary_files() {
    let dir = tempfile::tempdir().unwrap();
    for round in 0..12u64 {
        let base = dir.path().join(format!("r{round}.png"));
        let child = spawn_sequence(&base, 100_000);
        common::wait_for(&dir.path().join(format!("r{round}_0000.png")));
        // Vary where in a frame the signal lands.
        std::thread::sleep(Duration::from_micros(round * 1700));
        common::signal(child.id(), "-INT");
        let o = child.wait_with_output().unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(130), "round {round}: {err}");
        assert!(err.contains("interrupted: wrote"), "{err}");
        // One error line (after warnings about the frames done, if any).
        let errors = err.lines().filter(|l| !l.starts_with("marcher: warning:"));
        assert_eq!(errors.count(), 1, "{err}");
        assert!(
            temporaries(dir.path()).is_empty(),
            "round {round}: {:?}",
            names(dir.path())
        );
        for n in names(dir.path()) {
            assert!(image::open(dir.path().join(&n)).is_ok(), "{n} is not whole");
            std::fs::remove_file(dir.path().join(n)).unwrap();
        }
    }
}

/// SIGTERM (what `timeout`, Slurm's `scancel` and Kubernetes send) and
/// SIGHUP (a closed terminal) stop a sequence as Ctrl-C does: one line,
/// only whole frames, no temporary; the exit code is the one a shell
/// reports for a process that signal killed (143, 129).
#[test]
fn termination_signals_stop_a_sequence_as_ctrl_c_does() {
    let dir = tempfile::tempdir().unwrap();
    for (name, code) in [("-TERM", 143), ("-HUP", 129)] {
        let base = dir.path().join(format!("s{code}.png"));
        let child = spawn_sequence(&base, 100_000);
        common::wait_for(&dir.path().join(format!("s{code}_0000.png")));
        common::signal(child.id(), name);
        let o = child.wait_with_output().unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(code), "{name}: {err}");
        assert!(err.contains("interrupted: wrote"), "{name}: {err}");
        assert!(
            temporaries(dir.path()).is_empty(),
            "{name}: {:?}",
            names(dir.path())
        );
        for n in names(dir.path()) {
            assert!(image::open(dir.path().join(&n)).is_ok(), "{n} is not whole");
            std::fs::remove_file(dir.path().join(n)).unwrap();
        }
    }
}

/// A poster stopped part way says its warnings as shares of the pixels it
/// rendered (it once said 46097 pixels were 4609700.00% of them), and
/// writes nothing.
#[test]
fn an_interrupted_posters_shares_are_of_what_it_rendered() {
    use std::io::BufRead as _;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("poster.png");
    // 64 tiles; stopped after 40, below the sky (a fixed wait let a fast
    // machine finish the poster first, a slow one still in the sky,
    // where no shadow ray runs out of steps).
    // The seed with a shadow march too short for its light: its shadow
    // rays run out of steps past the warning's bar.
    let scene = dir.path().join("short.ron");
    std::fs::write(
        &scene,
        marcher::scene::SEED_SOURCE.replace("shadow_steps: 64", "shadow_steps: 6"),
    )
    .unwrap();
    let mut child = marcher()
        .arg("render")
        .arg(&scene)
        .args(["--width", "4096", "--height", "4096", "--tile", "512", "-o"])
        .arg(&out)
        .env("RUST_LOG", "marcher::job=debug")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = std::io::BufReader::new(child.stderr.take().unwrap()).lines();
    let mut err = String::new();
    let mut tiles = 0;
    for line in lines.by_ref() {
        let line = line.unwrap();
        if line.contains("poster: the tile at") {
            tiles += 1;
            if tiles == 40 {
                common::signal(child.id(), "-INT");
            }
        } else {
            err.push_str(&line);
            err.push('\n');
        }
    }
    let status = child.wait().unwrap();
    assert!(tiles < 64, "all {tiles} tiles rendered: {err}");
    assert_eq!(status.code(), Some(130), "{err}");
    assert!(
        err.contains("was not written (a poster is written whole)"),
        "{err}"
    );
    // The seed's shadow rays out of steps, as a share of the tiles done.
    let shares: Vec<f64> = err
        .lines()
        .filter(|l| l.starts_with("marcher: warning:"))
        .filter_map(|l| l.split_once('(')?.1.split_once('%')?.0.parse().ok())
        .collect();
    assert!(!shares.is_empty(), "no warning to read: {err}");
    for share in shares {
        assert!(share <= 100.0, "{share}%: {err}");
    }
    assert_eq!(names(dir.path()), ["short.ron"]);
}

/// SIGKILL cannot be caught, so a killed run may leave its temporary
/// file; the next run over the same folder recognises and removes it.
#[test]
fn a_killed_runs_leftovers_are_removed_by_the_next_run() {
    let dir = tempfile::tempdir().unwrap();
    let base = dir.path().join("k.png");
    // A leftover as a killed run leaves it (no process has this id), and
    // a few real kills at varying points.
    std::fs::write(dir.path().join(".marcher-4000000000-x1y2z3.part"), b"half").unwrap();
    for round in 0..4u64 {
        let child = spawn_sequence(&base, 100_000);
        common::wait_for(&dir.path().join("k_0000.png"));
        std::thread::sleep(Duration::from_micros(round * 2300));
        common::signal(child.id(), "-KILL");
        let _ = child.wait_with_output().unwrap();
        for n in names(dir.path())
            .into_iter()
            .filter(|n| n.ends_with(".png"))
        {
            std::fs::remove_file(dir.path().join(n)).unwrap();
        }
    }
    let o = render(
        &["--width", "16", "--height", "16"],
        &dir.path().join("next.png"),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // (A run killed in the microseconds between making a temporary and
    // locking it leaves its first name, `.marcher-new-*`, for a minute.)
    let left: Vec<String> = names(dir.path())
        .into_iter()
        .filter(|n| !n.starts_with(".marcher-new-"))
        .collect();
    assert_eq!(left, ["next.png"]);
}

/// A run in another PID namespace (a container, a pod sharing the volume)
/// writes a clip, whose temporary lives the whole run, as a PID that means
/// nothing here; a second run over the folder from here leaves it alone
/// (it once took a missing /proc entry for a dead writer, deleted it, and
/// the first run failed at its end), and the first run finishes. Needs
/// root, for `unshare --pid --mount-proc` (CI runs as root).
#[test]
fn a_run_in_another_pid_namespace_keeps_its_temporary() {
    let dir = tempfile::tempdir().unwrap();
    let clip = dir.path().join("clip.gif");
    // The writer's PID in its namespace: one past ns_last_pid, one no
    // process here has.
    let pid_max: u32 = std::fs::read_to_string("/proc/sys/kernel/pid_max")
        .ok()
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or(32768);
    let pid = (pid_max / 2..pid_max - 1)
        .rev()
        .find(|p| !Path::new(&format!("/proc/{p}")).exists())
        .expect("a free PID");
    let script = format!(
        "echo {} > /proc/sys/kernel/ns_last_pid && \"$0\" \"$@\"; exit $?",
        pid - 1
    );
    let child = Command::new("unshare")
        .args(["--pid", "--fork", "--mount-proc", "sh", "-c", &script])
        .arg(env!("CARGO_BIN_EXE_marcher"))
        .args([
            "render", "--width", "32", "--height", "18", "--frames", "600", "-o",
        ])
        .arg(&clip)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("unshare (util-linux)");
    let start = std::time::Instant::now();
    let part = loop {
        let found = temporaries(dir.path())
            .into_iter()
            .find(|n| n.starts_with(&format!(".marcher-{pid}-")));
        if let Some(n) = found {
            break n;
        }
        if start.elapsed() > Duration::from_secs(60) {
            let o = child.wait_with_output().unwrap();
            panic!(
                "no temporary of PID {pid} appeared (unshare needs root): {}",
                stderr(&o)
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(
        !Path::new(&format!("/proc/{pid}")).exists(),
        "PID {pid} runs here too now; the test cannot tell"
    );
    let o = render(
        &["--width", "8", "--height", "8"],
        &dir.path().join("other.png"),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "the first run: {}", stderr(&o));
    assert!(!dir.path().join(&part).exists());
    assert_eq!(names(dir.path()), ["clip.gif", "other.png"]);
}

/// `--force` replaces a regular file, and nothing else: a symbolic link,
/// a FIFO or a device stays what it was, with one line and exit 2.
#[test]
fn force_replaces_only_regular_files() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("target.txt");
    std::fs::write(&target, b"kept").unwrap();
    let link = dir.path().join("link.png");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let fifo = dir.path().join("fifo.png");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let cases: [(PathBuf, &str); 3] = [
        (link.clone(), "symbolic link"),
        (fifo.clone(), "not a regular file"),
        (PathBuf::from("/dev/null"), "not a regular file"),
    ];
    for (path, why) in cases {
        let o = render(&["--width", "8", "--height", "8", "--force"], &path);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{}: {err}", path.display());
        assert!(err.contains(why) && err.contains("--force"), "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert_eq!(std::fs::read(&target).unwrap(), b"kept");
    use std::os::unix::fs::FileTypeExt as _;
    assert!(std::fs::symlink_metadata(&fifo)
        .unwrap()
        .file_type()
        .is_fifo());
    assert!(temporaries(dir.path()).is_empty());
}

/// New files get 0666 less the umask, like any other tool's.
#[test]
fn new_files_follow_the_umask() {
    let dir = tempfile::tempdir().unwrap();
    for (umask, want) in [("022", 0o644), ("002", 0o664), ("077", 0o600)] {
        let out = dir.path().join(format!("u{umask}.png"));
        let o = Command::new("sh")
            .arg("-c")
            .arg(format!(
                "umask {umask}; exec \"$0\" render --width 8 --height 8 -o \"$1\""
            ))
            .arg(env!("CARGO_BIN_EXE_marcher"))
            .arg(&out)
            .env("MARCHER_VALIDATION", "0")
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        let mode = std::fs::metadata(&out).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, want, "umask {umask}: mode {mode:o}");
    }
}
