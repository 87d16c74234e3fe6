//! `vestib ports`: the serial ports of this machine, one line each or as JSON.

use super::CmdResult;
use vestib::serial::ports::{describe, list_ports};

/// What `vestib ports` was asked.
#[derive(Clone, Copy, Debug)]
pub struct Ports {
    /// Print the list as JSON.
    pub json: bool,
}

/// List the ports and print them, the paths aligned.
pub fn run(a: &Ports) -> CmdResult {
    let ports = list_ports();
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&ports).map_err(|e| e.to_string())?
        );
        return Ok(());
    }
    if ports.is_empty() {
        println!("no serial ports found");
        println!(
            "(USB adapters appear as /dev/ttyUSB* or /dev/ttyACM* when plugged in; \
             pseudo-terminals such as `vestib emulate --pty` are not listed)"
        );
        return Ok(());
    }
    let width = ports.iter().map(|p| p.path.len()).max().unwrap_or(0);
    for p in &ports {
        let line = describe(p);
        let rest = &line[p.path.len()..];
        println!("{:<width$}{rest}", p.path);
    }
    Ok(())
}
