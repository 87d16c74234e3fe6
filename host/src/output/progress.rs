//! Progress of a long run (SPH, modal studies) on stderr: on a terminal a bar with the
//! elapsed time and an estimate of what remains, redrawn in place; otherwise (a log
//! file, a batch job) one status line every [`status_every`] with the same numbers.
//! Both go to stderr, so `--json` output on stdout stays clean.

use std::io::IsTerminal;
use std::sync::mpsc::{self, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Time between two status lines when stderr is not a terminal: 10 s, or
/// `VESTIB_STATUS_EVERY_S` seconds (0.1-3600) when that is set.
pub fn status_every() -> Duration {
    std::env::var("VESTIB_STATUS_EVERY_S")
        .ok()
        .and_then(|v| v.trim().parse::<f64>().ok())
        .filter(|s| (0.1..=3600.0).contains(s))
        .map_or(Duration::from_secs(10), Duration::from_secs_f64)
}

/// What the run has done: a fraction in 0..=1 and a few words (`1234 steps`).
#[derive(Clone, Debug, Default)]
struct Done {
    fraction: f64,
    message: String,
}

/// `12.3 s`, `4 min 05 s`, `2 h 03 min`.
pub fn human_duration(s: f64) -> String {
    if !s.is_finite() || s < 0.0 {
        return "?".into();
    }
    if s < 60.0 {
        format!("{s:.1} s")
    } else if s < 3600.0 {
        format!("{} min {:02} s", (s / 60.0) as u64, (s % 60.0) as u64)
    } else {
        format!(
            "{} h {:02} min",
            (s / 3600.0) as u64,
            ((s % 3600.0) / 60.0) as u64
        )
    }
}

/// Time left if the rest goes as fast as what is done, s (`None` before anything is).
pub fn remaining_s(elapsed_s: f64, fraction: f64) -> Option<f64> {
    (fraction > 1e-6 && fraction.is_finite())
        .then(|| elapsed_s * (1.0 - fraction.min(1.0)) / fraction)
}

/// One status line: `sph spin-up: 42% (1234 steps), 12.0 s elapsed, ~16.6 s left`.
pub fn status_line(what: &str, fraction: f64, message: &str, elapsed_s: f64) -> String {
    let left = remaining_s(elapsed_s, fraction).map_or_else(
        || "estimating what is left".to_string(),
        |r| format!("~{} left", human_duration(r)),
    );
    let message = if message.is_empty() {
        String::new()
    } else {
        format!(" ({message})")
    };
    format!(
        "{what}: {:.0}%{message}, {} elapsed, {left}",
        100.0 * fraction.clamp(0.0, 1.0),
        human_duration(elapsed_s)
    )
}

/// A progress display for one run; see the module documentation.
pub struct Progress {
    what: String,
    started: Instant,
    bar: Option<indicatif::ProgressBar>,
    done: Arc<Mutex<Done>>,
    ticker: Option<(Sender<()>, JoinHandle<()>)>,
}

/// Resolution of the bar's position.
const BAR_LEN: u64 = 1000;

impl Progress {
    /// Starts showing the progress of `what` (`sph spin-up`, `modal study`).
    pub fn start(what: &str) -> Self {
        let done = Arc::new(Mutex::new(Done::default()));
        let started = Instant::now();
        if std::io::stderr().is_terminal() {
            let bar = indicatif::ProgressBar::new(BAR_LEN);
            bar.set_style(
                indicatif::ProgressStyle::with_template(&format!(
                    "{what} {{bar:40}} {{percent:>3}}% {{msg}}  {{elapsed}} elapsed, ~{{eta}} left"
                ))
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            bar.enable_steady_tick(Duration::from_millis(250));
            return Self {
                what: what.into(),
                started,
                bar: Some(bar),
                done,
                ticker: None,
            };
        }
        let (tx, rx) = mpsc::channel::<()>();
        let every = status_every();
        let shared = Arc::clone(&done);
        let name = what.to_string();
        let handle = std::thread::spawn(move || loop {
            match rx.recv_timeout(every) {
                Err(RecvTimeoutError::Timeout) => {
                    let d = shared.lock().map(|d| d.clone()).unwrap_or_default();
                    let elapsed = started.elapsed().as_secs_f64();
                    eprintln!("{}", status_line(&name, d.fraction, &d.message, elapsed));
                }
                _ => return,
            }
        });
        Self {
            what: what.into(),
            started,
            bar: None,
            done,
            ticker: Some((tx, handle)),
        }
    }

    /// The run has done `fraction` (0..=1) of its work; `message` says of what.
    pub fn set(&self, fraction: f64, message: impl Into<String>) {
        let message = message.into();
        if let Some(bar) = &self.bar {
            bar.set_position((fraction.clamp(0.0, 1.0) * BAR_LEN as f64) as u64);
            bar.set_message(message.clone());
        }
        if let Ok(mut d) = self.done.lock() {
            *d = Done { fraction, message };
        }
    }

    /// Prints a line above the bar (or as it is without one).
    pub fn println(&self, line: &str) {
        match &self.bar {
            Some(bar) => bar.println(line),
            None => eprintln!("{line}"),
        }
    }

    /// Ends the display: the bar is cleared; without a terminal a last line says how
    /// long the run took.
    pub fn finish(mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
        if let Some((tx, handle)) = self.ticker.take() {
            let _ = tx.send(());
            let _ = handle.join();
            eprintln!(
                "{}: done in {}",
                self.what,
                human_duration(self.started.elapsed().as_secs_f64())
            );
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
        if let Some((tx, handle)) = self.ticker.take() {
            let _ = tx.send(());
            let _ = handle.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estimates_what_is_left_from_what_is_done() {
        assert_eq!(remaining_s(10.0, 0.25), Some(30.0));
        assert_eq!(remaining_s(10.0, 0.0), None);
        assert_eq!(remaining_s(10.0, 1.0), Some(0.0));
        assert_eq!(human_duration(12.34), "12.3 s");
        assert_eq!(human_duration(245.0), "4 min 05 s");
        assert_eq!(human_duration(7385.0), "2 h 03 min");
        assert_eq!(
            status_line("sph spin-up", 0.42, "1234 steps", 12.0),
            "sph spin-up: 42% (1234 steps), 12.0 s elapsed, ~16.6 s left"
        );
        assert_eq!(
            status_line("modal study", 0.0, "", 1.0),
            "modal study: 0%, 1.0 s elapsed, estimating what is left"
        );
    }
}
