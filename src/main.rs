use std::process::ExitCode;

use clap::Parser;

/// What `println!` panics with when standard output cannot be written (a
/// closed pipe, a full disk).
const STDOUT_PANIC: &str = "failed printing to stdout";

fn main() -> ExitCode {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let opts = marcher::cli::Opts::parse();
    // Standard output that cannot be written ends the run with one line
    // (after unwinding, so every file in progress is cleaned up), not a
    // panic's report; any other panic is reported as ever.
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let message = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if !message.starts_with(STDOUT_PANIC) {
            default_hook(info);
        }
    }));
    let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| marcher::app::run(opts)));
    let result = match run {
        Ok(result) => result,
        Err(payload) => {
            let message = payload
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            if let Some(why) = message.strip_prefix(STDOUT_PANIC) {
                eprintln!(
                    "marcher: error: could not write to standard output{}",
                    why.trim_start_matches(':').trim().split_once(' ').map_or(
                        String::new(),
                        |_| format!(" ({})", why.trim_start_matches(':').trim())
                    )
                );
                return ExitCode::from(1);
            }
            std::panic::resume_unwind(payload);
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if marcher::error::gave_up_the_device(&e) => marcher::error::exit_abandoned(&e),
        Err(e) => {
            marcher::error::report(&e);
            ExitCode::from(marcher::error::exit_code(&e))
        }
    }
}
