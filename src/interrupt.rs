//! Ctrl-C (SIGINT) for the commands that write files: once the handler is
//! installed, an interruption no longer kills the process mid-write; the
//! command finishes the file at hand and stops between files, leaving no
//! temporary file behind.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Once;

static STOP: AtomicBool = AtomicBool::new(false);

/// Catches Ctrl-C from now on (idempotent).
pub fn install() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        if let Err(e) = ctrlc::set_handler(|| STOP.store(true, Ordering::SeqCst)) {
            log::warn!("cannot catch Ctrl-C: {e}");
        }
    });
}

/// Whether Ctrl-C was pressed since `install`.
pub fn requested() -> bool {
    STOP.load(Ordering::SeqCst)
}

/// The flag itself, for loops that take one.
pub fn flag() -> &'static AtomicBool {
    &STOP
}

/// The error a command stopped by Ctrl-C ends with (exit code 130, as a
/// shell reports a process killed by SIGINT).
#[derive(Debug, thiserror::Error)]
#[error("interrupted: {0}")]
pub struct Interrupted(pub String);
