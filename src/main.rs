use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let opts = marcher::cli::Opts::parse();
    match marcher::app::run(opts) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if marcher::error::gave_up_the_device(&e) => marcher::error::exit_abandoned(&e),
        Err(e) => {
            marcher::error::report(&e);
            ExitCode::from(marcher::error::exit_code(&e))
        }
    }
}
