use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let opts = marcher::cli::Opts::parse();
    match marcher::app::run(opts) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // One line: the error and its causes, outermost first.
            eprintln!("marcher: error: {e:#}");
            if e.is::<marcher::interrupt::Interrupted>() {
                ExitCode::from(130)
            } else if marcher::error::is_bad_input(&e) {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}
