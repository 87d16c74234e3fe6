//! The `vestib` binary: [`cli`] parses the flags into settings, [`commands`] runs one
//! subcommand on them through the `vestib` library. Only this crate knows clap.

mod cli;
mod commands;

use clap::Parser;
use cli::{Cli, Command, SynthCommand};
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = Cli::parse();
    vestib::limits::set_allow_large(cli.allow_large);
    if !matches!(cli.command, Command::Stream(_) | Command::Emulate(_)) {
        quiet_on_closed_pipe();
    }
    let result = match &cli.command {
        Command::Motion(a) => a.settings().and_then(|s| commands::motion::run(&s)),
        Command::Synth(SynthCommand::Maneuver(a)) => {
            a.settings().and_then(|s| commands::synth::maneuver(&s))
        }
        Command::Synth(SynthCommand::Cohort(a)) => commands::synth::cohort(&a.settings()),
        Command::Calibrate(a) => a.settings().and_then(|s| commands::calibrate::run(&s)),
        Command::Simulate(a) => a.settings().and_then(|s| commands::simulate::run(&s)),
        Command::Replay(a) => a.settings().and_then(|s| commands::replay::run(&s)),
        Command::Convergence(a) => a.settings().and_then(|s| commands::convergence::run(&s)),
        Command::Sweep(a) => a.settings().and_then(|s| commands::sweep::run(&s)),
        Command::Batch(c) => commands::batch::run(c),
        Command::Counts(a) => a.settings().and_then(|s| commands::counts::run(&s)),
        Command::Epochs(a) => a.settings().and_then(|s| commands::epochs::run(&s)),
        Command::Dhi(a) => a.settings().and_then(|s| commands::dhi::run(&s)),
        Command::Stats(a) => a.settings().and_then(|s| commands::stats::run(&s)),
        Command::Study(a) => a.settings().and_then(|s| commands::study::run(&s)),
        Command::Tone(a) => a.settings().and_then(|s| commands::tone::run(&s)),
        Command::Ports(a) => commands::ports::run(&commands::ports::Ports { json: a.json }),
        Command::Stream(a) => a.settings().and_then(|s| commands::stream::run(&s)),
        Command::Emulate(a) => a.settings().and_then(|s| commands::emulate::run(&s)),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("error: {msg}");
            ExitCode::FAILURE
        }
    }
}

/// `vestib ... | head` ends quietly when the reader closes the pipe, as Unix tools do
/// (Rust ignores SIGPIPE, so `println!` would panic on the broken pipe). Not for
/// `stream` and `emulate`, which handle a port that goes away themselves.
fn quiet_on_closed_pipe() {
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of one signal at start-up, before any
    // thread is spawned; no handler is installed.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}
