//! `vestib emulate`: a recording played out of a serial port or a pseudo-terminal as
//! a sensor would, to test `vestib stream` without hardware.

use super::{read_recording, CmdResult};
use std::io::Write;
use std::path::PathBuf;
use vestib::recording::ReadOptions;
use vestib::serial::emulate::{self, describe_report, EmulateSettings, Notice, Source};
use vestib::serial::EmulateProtocol;

/// What `vestib emulate` was asked.
#[derive(Clone, Debug)]
pub struct Emulate {
    /// The recording (or, with the raw protocol, any file).
    pub recording: PathBuf,
    /// How to read the recording.
    pub read: ReadOptions,
    /// Where and how to play it.
    pub settings: EmulateSettings,
    /// Print the report as JSON.
    pub json: bool,
}

/// Read the source, play it (the pseudo-terminal's path first on stdout), report.
pub fn run(a: &Emulate) -> CmdResult {
    let source = match a.settings.protocol {
        EmulateProtocol::Raw => Source::Raw(
            std::fs::read(&a.recording)
                .map_err(|e| format!("{}: cannot read the file: {e}", a.recording.display()))?,
        ),
        _ => Source::Recording(Box::new(read_recording(&a.recording, &a.read)?)),
    };
    let report = emulate::run(&a.settings, source, &mut |n| match n {
        Notice::CsvHint(h) => eprintln!("{h}"),
        Notice::PtyReady(path) => {
            // The first line on stdout: what the reader opens.
            println!("{path}");
            let _ = std::io::stdout().flush();
        }
        Notice::Dropped {
            after_s,
            unread,
            back_in_s,
        } => eprintln!(
            "emulate: dropped the connection after {after_s:.1} s ({unread} bytes unread \
             were lost); back in {back_in_s} s"
        ),
        Notice::Connected(path) => eprintln!("emulate: connected again: {path}"),
    })
    .map_err(|e| e.to_string())?;
    if a.json {
        println!(
            "{}",
            serde_json::to_string(&report).map_err(|e| e.to_string())?
        );
    } else {
        print!("{}", describe_report(&report));
    }
    Ok(())
}
