//! What `vestib stream` shows while it runs: on a terminal a screen redrawn in place
//! (cursor home, clear to the end) at most `REDRAW_EVERY`; otherwise one status line
//! on stderr every `STATUS_EVERY`.

use super::live::HeadNow;
use std::collections::VecDeque;
use std::fmt::Write as _;
use std::io::Write;
use std::time::{Duration, Instant};
use vestib_sim::simulation::CanalReading;

/// Shortest time between two redraws of the terminal view (5 per second).
pub(crate) const REDRAW_EVERY: Duration = Duration::from_millis(200);
/// Time between two status lines when stdout is not a terminal.
pub(crate) const STATUS_EVERY: Duration = Duration::from_secs(5);
/// Window over which the sample rate is measured.
const RATE_WINDOW: Duration = Duration::from_secs(1);
/// Half-width of a cupula bar, characters.
const BAR_HALF: usize = 20;
/// Volume at which a bar is full, pL, unless larger volumes were seen: about the
/// cupula volume of a 100 deg/s head step (see the README's canal model).
const BAR_FULL_PL: f64 = 100.0;

/// Arrival rate of samples over the last second.
#[derive(Debug, Default)]
pub struct RateMeter {
    arrivals: VecDeque<(Instant, u64)>,
}

impl RateMeter {
    /// `n` samples arrived at `now`.
    pub fn add(&mut self, now: Instant, n: u64) {
        if n > 0 {
            self.arrivals.push_back((now, n));
        }
        self.trim(now);
    }

    fn trim(&mut self, now: Instant) {
        while let Some(&(t, _)) = self.arrivals.front() {
            if now.duration_since(t) > RATE_WINDOW {
                self.arrivals.pop_front();
            } else {
                break;
            }
        }
    }

    /// Samples per second over the last second, Hz.
    pub fn rate_hz(&mut self, now: Instant) -> f64 {
        self.trim(now);
        self.arrivals.iter().map(|(_, n)| *n).sum::<u64>() as f64 / RATE_WINDOW.as_secs_f64()
    }
}

/// Everything one frame of the view shows.
pub struct Snapshot<'a> {
    pub port: &'a str,
    /// `connected`, or what is happening instead (`reconnecting (3.5 s)`).
    pub state: String,
    pub elapsed_s: f64,
    pub head: Option<HeadNow>,
    pub canals: &'a [CanalReading],
    pub rate_hz: f64,
    /// `(name, value)` pairs, in order.
    pub counters: Vec<(&'static str, u64)>,
    pub recording: Option<String>,
    pub notice: Option<&'a str>,
}

/// The terminal screen of a snapshot (without the escape codes).
pub fn render(s: &Snapshot, bar_full_pl: f64) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "vestib stream {}  {}  {:.0} s  {:.1} Hz",
        s.port, s.state, s.elapsed_s, s.rate_hz
    );
    match &s.head {
        Some(h) => {
            let _ = writeln!(
                o,
                "head ({}): pitch {:+6.1} deg (+ nose down)  roll {:+6.1} deg (+ right ear \
                 down)  device t {:.3} s",
                h.method, h.pitch_deg, h.roll_deg, h.t_s
            );
        }
        None => o.push_str("head: waiting for the first intact sample\n"),
    }
    if !s.canals.is_empty() {
        let _ = writeln!(
            o,
            "cupula volume displacement, pL (+ excites the canal, as in canals.csv; bar \
             full at {bar_full_pl:.0} pL):"
        );
        for c in s.canals {
            let pl = c.excitation_m3 * 1e15;
            let _ = writeln!(
                o,
                "  {:<18} {:+9.2}  {}  {:+7.2} deg/s",
                c.canal.name(),
                pl,
                bar(pl, bar_full_pl),
                c.equivalent_dps
            );
        }
    }
    let parts: Vec<String> = s.counters.iter().map(|(k, v)| format!("{k} {v}")).collect();
    let _ = writeln!(o, "{}", parts.join("  "));
    if let Some(r) = &s.recording {
        let _ = writeln!(o, "recording {r}");
    }
    if let Some(n) = s.notice {
        let _ = writeln!(o, "{n}");
    }
    o
}

/// `[----------|###       ]`: left of the bar's middle for negative values.
fn bar(v: f64, full: f64) -> String {
    let n = ((v.abs() / full) * BAR_HALF as f64)
        .round()
        .min(BAR_HALF as f64) as usize;
    let (left, right) = if v < 0.0 {
        (
            format!("{}{}", " ".repeat(BAR_HALF - n), "#".repeat(n)),
            " ".repeat(BAR_HALF),
        )
    } else {
        (
            " ".repeat(BAR_HALF),
            format!("{}{}", "#".repeat(n), " ".repeat(BAR_HALF - n)),
        )
    };
    format!("[{left}|{right}]")
}

/// One status line for stderr.
pub fn status_line(s: &Snapshot) -> String {
    let mut o = format!("{:.0} s {} {:.1} Hz", s.elapsed_s, s.state, s.rate_hz);
    if let Some(h) = &s.head {
        let _ = write!(o, " pitch {:+.1} roll {:+.1} deg", h.pitch_deg, h.roll_deg);
    }
    for (k, v) in &s.counters {
        let _ = write!(o, " {k} {v}");
    }
    o
}

/// Decides when to draw, and draws.
pub struct View {
    tty: bool,
    last: Option<Instant>,
    bar_full_pl: f64,
}

impl View {
    /// `tty`: redraw in place on stdout (the first frame at once); else status lines on
    /// stderr, the first after `STATUS_EVERY`.
    pub fn new(tty: bool) -> Self {
        Self {
            tty,
            last: (!tty).then(Instant::now),
            bar_full_pl: BAR_FULL_PL,
        }
    }

    /// Whether a frame is due now (call [`View::draw`] then).
    pub fn due(&self, now: Instant) -> bool {
        let every = if self.tty { REDRAW_EVERY } else { STATUS_EVERY };
        match self.last {
            None => true,
            Some(t) => now.duration_since(t) >= every,
        }
    }

    pub fn draw(&mut self, now: Instant, s: &Snapshot) {
        self.last = Some(now);
        if self.tty {
            let peak = s
                .canals
                .iter()
                .map(|c| (c.excitation_m3 * 1e15).abs())
                .fold(0.0, f64::max);
            self.bar_full_pl = self.bar_full_pl.max(peak);
            let mut out = std::io::stdout().lock();
            // Cursor home, the screen, clear to the end of the screen.
            let _ = write!(out, "\x1b[H{}\x1b[J", render(s, self.bar_full_pl));
            let _ = out.flush();
        } else {
            eprintln!("{}", status_line(s));
        }
    }

    /// Before the first frame on a terminal: clear the screen once.
    pub fn start(&self) {
        if self.tty {
            let mut out = std::io::stdout().lock();
            let _ = write!(out, "\x1b[2J\x1b[H");
            let _ = out.flush();
        }
    }

    pub fn is_tty(&self) -> bool {
        self.tty
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rate_over_the_last_second() {
        let mut m = RateMeter::default();
        let t0 = Instant::now();
        for i in 0..300u64 {
            m.add(t0 + Duration::from_millis(i * 5), 1);
        }
        let now = t0 + Duration::from_millis(1495);
        let r = m.rate_hz(now);
        assert!((r - 200.0).abs() <= 1.0, "{r}");
        assert_eq!(m.rate_hz(now + Duration::from_secs(3)), 0.0);
    }

    #[test]
    fn screen_shows_head_canals_and_counters() {
        use vestib_sim::geometry::CanalId;
        let reading = |name: &str, pl: f64, dps: f64| CanalReading {
            canal: CanalId::parse(name).expect("a canal"),
            volume_m3: 0.0,
            excitation_m3: pl * 1e-15,
            otoconia_excitation_m3: 0.0,
            equivalent_dps: dps,
        };
        let canals = vec![
            reading("right-posterior", 50.0, 2.0),
            reading("left-horizontal", -100.0, -4.0),
        ];
        let s = Snapshot {
            port: "/dev/ttyUSB0",
            state: "connected".into(),
            elapsed_s: 12.0,
            head: Some(HeadNow {
                t_s: 1.5,
                pitch_deg: 30.0,
                roll_deg: -5.0,
                method: "fusion",
            }),
            canals: &canals,
            rate_hz: 200.0,
            counters: vec![("samples", 2400), ("corrupted", 3)],
            recording: None,
            notice: None,
        };
        let text = render(&s, 100.0);
        assert!(text.contains("pitch  +30.0 deg"), "{text}");
        assert!(text.contains(&format!(
            "[{}|{}{}]",
            " ".repeat(20),
            "#".repeat(10),
            " ".repeat(10)
        )));
        assert!(text.contains(&format!("[{}|{}]", "#".repeat(20), " ".repeat(20))));
        assert!(text.contains("samples 2400  corrupted 3"));
        assert!(status_line(&s).contains("200.0 Hz pitch +30.0 roll -5.0 deg samples 2400"));
    }
}
