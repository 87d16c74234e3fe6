//! `vestib stream`: a live sensor on a serial port through the head-motion pipeline,
//! recorded as it arrives; the counters at the end.

use super::CmdResult;
use vestib::serial::stream::{self, describe_report, StreamSettings};

/// Stream until told to stop, then print the counters (JSON or text).
pub fn run(a: &StreamSettings) -> CmdResult {
    let outcome = stream::run(a).map_err(|e| e.to_string())?;
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&outcome.report).map_err(|e| e.to_string())?
        );
    } else {
        if outcome.on_terminal {
            println!();
        }
        print!("{}", describe_report(&outcome.report, &outcome.why));
        if let Some((path, samples)) = &outcome.recording {
            println!("recording    {} ({samples} samples)", path.display());
        }
    }
    match outcome.error {
        Some(e) => Err(e.to_string()),
        None => Ok(()),
    }
}
