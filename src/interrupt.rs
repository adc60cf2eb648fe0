//! Interruptions for the commands that write files: Ctrl-C (SIGINT), and
//! SIGTERM and SIGHUP, which `timeout`, Slurm's `scancel`, Kubernetes and a
//! closed terminal send. Once the handler is installed, none of them kills
//! the process mid-write; the command finishes the file at hand and stops
//! between files, leaving no temporary file behind, and exits as a shell
//! reports a process the signal killed (128 + its number: 130, 143, 129).

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};

/// The signals caught.
const CAUGHT: [i32; 3] = [SIGINT, SIGTERM, SIGHUP];

/// The last signal caught, 0 for none.
fn last() -> &'static Arc<AtomicUsize> {
    static LAST: OnceLock<Arc<AtomicUsize>> = OnceLock::new();
    LAST.get_or_init(|| Arc::new(AtomicUsize::new(0)))
}

/// Catches the signals from now on (idempotent).
pub fn install() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        for sig in CAUGHT {
            // A signal the caller ignores stays ignored (`nohup`, a
            // `trap '' TERM`, and SIGINT for a background job of a shell
            // script, as POSIX shells set it): catching it would end what
            // they meant to keep running.
            if ignored(sig) {
                continue;
            }
            if let Err(e) = signal_hook::flag::register_usize(sig, last().clone(), sig as usize) {
                log::warn!("cannot catch signal {sig}: {e}");
            }
        }
    });
}

/// Whether `sig`'s disposition is to be ignored.
fn ignored(sig: i32) -> bool {
    // SAFETY: sigaction with a null new action only reads the current one
    // into `old`, a plain C struct that may be all zeros.
    unsafe {
        let mut old: libc::sigaction = std::mem::zeroed();
        libc::sigaction(sig, std::ptr::null(), &mut old) == 0 && old.sa_sigaction == libc::SIG_IGN
    }
}

/// Whether one of the signals came since `install`.
pub fn requested() -> bool {
    last().load(Ordering::SeqCst) != 0
}

/// The flag itself, for loops that take one (non-zero: stop).
pub fn flag() -> &'static AtomicUsize {
    last()
}

/// The signal that stopped the command (SIGINT where none did: an
/// `Interrupted` made without one is taken as Ctrl-C).
pub fn signal() -> i32 {
    match last().load(Ordering::SeqCst) {
        0 => SIGINT,
        n => n as i32,
    }
}

/// The error a command stopped by a signal ends with (exit code 128 plus
/// the signal's number).
#[derive(Debug, thiserror::Error)]
#[error("interrupted: {0}")]
pub struct Interrupted(pub String);
