//! How an error ends the program: the one line it prints, and the exit
//! code (2 for the user's input, 128 plus the signal for an interruption:
//! 130 for Ctrl-C, 143 for SIGTERM, 129 for SIGHUP; 1 for the system).

/// A mistake in what the user asked for: a flag, a path, a size.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct BadInput(pub String);

/// Shorthand for returning a `BadInput` through `anyhow`.
pub fn bad_input(message: impl Into<String>) -> anyhow::Error {
    BadInput(message.into()).into()
}

/// Whether an error chain was caused by the user's input.
pub fn is_bad_input(error: &anyhow::Error) -> bool {
    error.chain().any(|e| {
        e.is::<BadInput>()
            || e.downcast_ref::<crate::scene::CompileError>()
                .is_some_and(|c| c.in_user_file)
            || matches!(
                e.downcast_ref::<crate::vulkan::VkError>(),
                Some(crate::vulkan::VkError::NoSuchDevice(_))
            )
    })
}

/// Whether the error gave the GPU up (lost, or a frame that never
/// finished): the driver may still be running that frame on its own
/// threads, in memory the process would free on the way out.
pub fn gave_up_the_device(error: &anyhow::Error) -> bool {
    error.chain().any(|e| {
        matches!(
            e.downcast_ref::<crate::vulkan::VkError>(),
            Some(crate::vulkan::VkError::DeviceLost(_) | crate::vulkan::VkError::Timeout(_))
        )
    })
}

/// The exit code for an error that ends the program.
pub fn exit_code(error: &anyhow::Error) -> u8 {
    if error.is::<crate::interrupt::Interrupted>() {
        (128 + crate::interrupt::signal()) as u8
    } else if is_bad_input(error) {
        2
    } else {
        1
    }
}

/// Says the error on one line (its causes outermost first) on stderr.
pub fn report(error: &anyhow::Error) {
    eprintln!("marcher: error: {}", one_line(&format!("{error:#}")));
}

/// A message as one short line whatever it quotes: control characters (a
/// newline or an escape sequence in a file name) escaped, and any word
/// longer than a path needs cut as echoed names are.
pub fn one_line(message: &str) -> String {
    const LONGEST: usize = 160;
    let escaped: String = message
        .chars()
        .flat_map(|c| {
            let e: Vec<char> = if c.is_control() {
                c.escape_debug().collect()
            } else {
                vec![c]
            };
            e
        })
        .collect();
    escaped
        .split(' ')
        .map(|word| {
            let n = word.chars().count();
            if n > LONGEST {
                crate::scene::source::cut(word, 48, n)
            } else {
                word.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// Reports an error that gave the device up and ends the process at once,
/// running no destructor and no exit handler: a CPU driver's threads may
/// still be executing the abandoned frame, and tearing down the window, the
/// driver or its compiler under them corrupts the heap (seen as glibc's
/// "corrupted size vs. prev_size" abort after the error line).
pub fn exit_abandoned(error: &anyhow::Error) -> ! {
    report(error);
    // SAFETY: _exit ends the process without touching its memory; stderr is
    // unbuffered, so the line above is already written.
    unsafe { libc::_exit(i32::from(exit_code(error))) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_error_stays_one_short_line() {
        assert_eq!(one_line("no file `a\nb.ron`"), "no file `a\\nb.ron`");
        assert_eq!(one_line("e\u{1b}[2J"), "e\\u{1b}[2J");
        let long = format!("`{}.ron`: there is none", "y".repeat(3000));
        let cut = one_line(&long);
        assert!(
            cut.len() < 120 && cut.contains("(3007 characters)"),
            "{cut}"
        );
        assert!(cut.ends_with(" there is none"), "{cut}");
    }
}
