//! Writes a deterministic week of 30 Hz raw acceleration as an ActiGraph `.gt3x` (a
//! Link's layout: `info.txt`, and `log.bin` with one ACTIVITY2 record per second, i16
//! in 1/256 g), for the raw-file-to-minutes-per-day benchmark against pygt3x +
//! agcounts + pandas (`bench/chain_vs_peer.sh`, BENCHMARKS.md "Raw GT3X to minutes per
//! day").
//!
//!   cargo run --release -p vestib --features testdata --example chain_week_gt3x -- OUT.gt3x [DAYS]
//!
//! The recording starts on 2023-06-13 at 10:00 device time (so the first and last days
//! are partial) and follows a daily plan, minute by minute, from a seeded generator:
//! asleep 23:15-06:45 lying down (still, a turn now and then); the device off on a
//! table 07:00-08:15 (exactly constant values: zero counts, with one small knock, a
//! spike minute of a few counts); awake bouts of 1-30 min that are sedentary (sitting,
//! with fidgeting), light, moderate (walking) or vigorous (running), with cadence and
//! amplitude rising with the intensity; and on the fifth day the device off from 12:00
//! to 21:00 (an invalid day under 8 h of wear). Deterministic: the same bytes each run.

use std::f64::consts::TAU;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use vestib::testdata::raw_files::{gt3x_activity2, gt3x_record, write_gt3x};

/// 2023-06-13 10:00:00, device local time as Unix seconds.
const START_S: i64 = 1_686_650_400;
/// Seconds from 0001-01-01 to 1970-01-01 (.NET ticks in info.txt).
const DOTNET_EPOCH_TO_UNIX_S: i64 = 62_135_596_800;
const RATE: u32 = 30;
/// Counts per g of the i16 values.
const SCALE: f64 = 256.0;

/// What the wearer (or the device) does in a minute.
#[derive(Clone, Copy, Debug, PartialEq)]
enum State {
    Asleep,
    Off,
    /// Off, knocked once during the minute.
    OffKnock,
    Sitting,
    Light,
    Moderate,
    Vigorous,
}

/// A seeded xorshift64* generator.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Roughly normal (sum of four uniforms), mean 0, sd `sd`.
    fn normal(&mut self, sd: f64) -> f64 {
        let s: f64 = (0..4).map(|_| self.unit()).sum::<f64>() - 2.0;
        s * sd * 1.732_050_807_568_877
    }
}

/// The plan: one state per minute of the recording, and a level in [0, 1] that scales
/// the movement within its state.
fn plan(minutes: usize, rng: &mut Rng) -> Vec<(State, f64)> {
    let mut out = Vec::with_capacity(minutes);
    let mut bout_left = 0usize;
    let mut bout = (State::Sitting, 0.5);
    for m in 0..minutes {
        let clock_min = (START_S / 60) as usize + m;
        let day = m / 1440; // days since the start, for the day without wear
        let min_of_day = clock_min % 1440;
        let h = min_of_day as f64 / 60.0;
        let state = if !(6.75..23.25).contains(&h) {
            (State::Asleep, rng.unit())
        } else if (7.0..8.25).contains(&h) {
            // Off on the table; the knock 20 min in.
            let knock = min_of_day == 7 * 60 + 20;
            (if knock { State::OffKnock } else { State::Off }, 0.5)
        } else if day == 4 && (12.0..21.0).contains(&h) {
            (State::Off, 0.5)
        } else {
            if bout_left == 0 {
                bout_left = 1 + (rng.unit() * 30.0) as usize;
                let r = rng.unit();
                let s = if r < 0.5 {
                    State::Sitting
                } else if r < 0.8 {
                    State::Light
                } else if r < 0.95 {
                    State::Moderate
                } else {
                    State::Vigorous
                };
                bout = (s, rng.unit());
            }
            bout_left -= 1;
            bout
        };
        out.push(state);
    }
    out
}

/// The sample generator: continuous phases so steps do not jump at minute edges.
struct Body {
    rng: Rng,
    step_phase: f64,
    /// Seconds of the current fidget or turn left, and its frequency.
    burst: (f64, f64),
}

impl Body {
    /// One sample in g (X, Y, Z; Y vertical when worn on the hip) at time `t` s.
    fn sample(&mut self, t: f64, state: State, level: f64, minute_start: bool) -> [f64; 3] {
        let dt = 1.0 / f64::from(RATE);
        if minute_start {
            // A fidget while sitting or a turn while asleep, now and then.
            let chance = match state {
                State::Sitting => 0.5,
                State::Asleep => 0.08,
                _ => 0.0,
            };
            if self.rng.unit() < chance {
                self.burst = (1.0 + 6.0 * self.rng.unit(), 0.8 + 2.0 * self.rng.unit());
            } else {
                self.burst = (0.0, 1.0);
            }
        }
        let burst = if self.burst.0 > 0.0 {
            self.burst.0 -= dt;
            (TAU * self.burst.1 * t).sin()
        } else {
            0.0
        };
        match state {
            State::Off => [0.0, 0.0, 1.0],
            State::OffKnock => {
                let knock = (t % 60.0 - 30.0).abs() < 0.15;
                [0.0, if knock { 0.3 } else { 0.0 }, 1.0]
            }
            State::Asleep => {
                // Lying on the back (gravity on Z), breathing, a turn now and then.
                let breath = 0.003 * (TAU * 0.25 * t).sin();
                [
                    0.10 + 0.08 * burst + self.rng.normal(0.002),
                    0.05 + 0.05 * burst + breath,
                    0.99 + self.rng.normal(0.002),
                ]
            }
            State::Sitting => [
                0.30 + 0.10 * burst * (0.5 + level) + self.rng.normal(0.003),
                -0.95 + 0.12 * burst * (0.5 + level) + self.rng.normal(0.003),
                0.05 + 0.05 * burst + self.rng.normal(0.003),
            ],
            State::Light | State::Moderate | State::Vigorous => {
                let (cadence, amp) = match state {
                    State::Light => (1.5 + 0.2 * level, 0.05 + 0.10 * level),
                    State::Moderate => (1.8 + 0.2 * level, 0.30 + 0.25 * level),
                    _ => (2.5 + 0.4 * level, 0.90 + 0.80 * level),
                };
                self.step_phase += TAU * cadence * dt;
                let p = self.step_phase;
                [
                    0.05 + 0.4 * amp * (p * 0.5).sin() + self.rng.normal(0.01),
                    -1.0 + amp * p.sin()
                        + 0.3 * amp * (2.0 * p + 0.4).sin()
                        + self.rng.normal(0.01),
                    0.10 + 0.3 * amp * (p + 1.1).cos() + self.rng.normal(0.01),
                ]
            }
        }
    }
}

fn main() -> io::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(out) = args.first() else {
        eprintln!("usage: chain_week_gt3x OUT.gt3x [DAYS]");
        std::process::exit(2);
    };
    let days: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(7);
    let seconds = days * 86_400;
    let mut rng = Rng(0x5eed_2023_0613);
    let plan = plan((seconds / 60) as usize, &mut rng);
    let mut body = Body {
        rng,
        step_phase: 0.0,
        burst: (0.0, 1.0),
    };

    let ticks = |unix_s: i64| (unix_s + DOTNET_EPOCH_TO_UNIX_S) * 10_000_000;
    let end_s = START_S + seconds as i64;
    let info = format!(
        "Serial Number: TAS1H52220588\nDevice Type: Link\nFirmware: 1.7.2\nBattery Voltage: 4.10\n\
         Sample Rate: {RATE}\nStart Date: {}\nStop Date: {}\nLast Sample Time: {}\n\
         Download Date: {}\nAcceleration Scale: {SCALE:.1}\nAcceleration Min: -8.0\n\
         Acceleration Max: 8.0\nTimeZone: 00:00:00\n",
        ticks(START_S),
        ticks(end_s),
        ticks(end_s),
        ticks(end_s + 3600),
    );
    let mut samples = Vec::with_capacity(RATE as usize);
    write_gt3x(BufWriter::new(File::create(out)?), &info, |log| {
        for s in 0..seconds {
            let (state, level) = plan[(s / 60) as usize];
            samples.clear();
            for k in 0..RATE {
                let t = s as f64 + f64::from(k) / f64::from(RATE);
                let g = body.sample(t, state, level, s % 60 == 0 && k == 0);
                samples.push(g.map(|v| (v * SCALE).round().clamp(-32768.0, 32767.0) as i16));
            }
            let second = (START_S + s as i64) as u32;
            log.write_all(&gt3x_record(0x1A, second, &gt3x_activity2(&samples), false))?;
        }
        Ok(())
    })?;
    let mut stdout = io::stdout();
    writeln!(
        stdout,
        "{} samples at {RATE} Hz, {days} days",
        seconds * u64::from(RATE)
    )
}
