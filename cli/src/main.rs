//! `candela`: the command line of the Candela renderer (DESIGN.md).

mod args;
mod bench;
mod device_choice;
mod plot;
mod progress;
mod render;
mod scene_setup;
mod stats;
mod trace;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = args::Cli::parse();
    let result = match cli.command {
        args::Command::Render(a) => render::run(a),
        args::Command::Trace(a) => trace::run(a),
        args::Command::Bench(a) => bench::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("candela: error: {e}");
            ExitCode::FAILURE
        }
    }
}
