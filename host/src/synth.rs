//! Synthetic recordings from a known head motion, with the ground truth alongside.
//!
//! A test movement (flexion-extension, postures, six-position) is a
//! [`KeyframeTrajectory`] (Euler-angle postures joined by minimum-jerk moves about a
//! pivot at the neck); a clinical maneuver (Dix-Hallpike, Epley, Semont, BBQ roll,
//! Gufoni, sham) is the scripted [`KeyframeMotion`] of `vestib-sim` (slerps with
//! analytic angular velocity and specific force), about the same pivot. The sensor
//! model turns the exact specific force into what a BIOPAC-style analog accelerometer
//! would output: volts with an offset, a gain, white noise, linear offset drift and
//! rail saturation. The recording's metadata states
//! the *nominal* calibration, so any offset or gain error stays in the data until the
//! user calibrates, as with a real sensor.

use crate::recording::{Recording, RecordingMeta};
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};
use std::io::Write;
use std::path::{Path, PathBuf};
use vestib_firmware::{AccUnit, GyroUnit, STANDARD_GRAVITY_MPS2};
use vestib_sim::math::{quat_from_rotation, wxyz, Vector};
use vestib_sim::motion::kinematics::{self, KeyframeTrajectory, KinematicSample, Posture};
use vestib_sim::motion::{
    HeadMotion, KeyframeMotion, ManeuverError, ManeuverKind, ManeuverSpec, Side,
};

/// The maneuvers `vestib synth maneuver` knows; [`Maneuver::help`] describes each.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Maneuver {
    /// The thesis' flexion-extension test movement.
    FlexionExtension,
    /// A slow sequence of still postures.
    Postures,
    /// The six-position static calibration.
    SixPosition,
    /// Dix-Hallpike test toward the affected side.
    DixHallpike,
    /// Epley maneuver for the posterior canal.
    Epley,
    /// Semont maneuver.
    Semont,
    /// BBQ (Lempert) roll for the horizontal canal.
    BbqRoll,
    /// Gufoni maneuver.
    Gufoni,
    /// Sham: lie straight back and sit up.
    Sham,
    /// Supine roll test for the horizontal canal.
    SupineRoll,
    /// Yacovino maneuver for the anterior canal.
    Yacovino,
}

crate::named!(Maneuver, "maneuver", {
    FlexionExtension => "flexion-extension",
    Postures => "postures",
    SixPosition => "six-position",
    DixHallpike => "dix-hallpike",
    Epley => "epley",
    Semont => "semont",
    BbqRoll => "bbq-roll",
    Gufoni => "gufoni",
    Sham => "sham",
    SupineRoll => "supine-roll",
    Yacovino => "yacovino",
});

/// Options of the clinical maneuvers ([`Maneuver::clinical`]); the test movements
/// take none.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ManeuverOptions {
    /// The affected ear. Default right.
    pub side: Option<Side>,
    /// A named parameter set ([`ManeuverKind::presets`]).
    pub preset: Option<String>,
    /// Parameter overrides `KEY=VALUE`, keys of the maneuver's params struct in
    /// `vestib_sim::motion::maneuvers` (e.g. `hold_s`, `transition_s`).
    pub params: Vec<(String, String)>,
}

impl ManeuverOptions {
    fn is_empty(&self) -> bool {
        self.side.is_none() && self.preset.is_none() && self.params.is_empty()
    }
}

impl Maneuver {
    /// What the maneuver is, as `--help` lists it.
    pub fn help(self) -> &'static str {
        match self {
            Maneuver::FlexionExtension => {
                "The thesis' flexion-extension test movement (Contribution II, Fig. 1): head \
                 backward ~40 deg, forward through ~92 deg, back ~52 deg to upright, with \
                 reversals near 1.2 s and 3.2 s; planar, about a neck pivot 0.2 m below the \
                 sensor"
            }
            Maneuver::Postures => {
                "A slow sequence of still postures (flexion, extension, both lateral tilts, a \
                 yaw turn, lying back) with 3-5 s holds, 42 s"
            }
            Maneuver::SixPosition => {
                "The six-position static calibration: the sensor (not a head) placed still \
                 with each axis up and down, 4 s each, rotating in place"
            }
            Maneuver::DixHallpike => {
                "Dix-Hallpike test toward the affected side (`--side`): head turned 45 deg, \
                 supine with the neck extended 20 deg, 30-s hold, sit up"
            }
            Maneuver::Epley => {
                "Epley maneuver for the posterior canal of `--side`: 45 deg turn, \
                 Dix-Hallpike position, 90 deg turn to the healthy side, roll onto it, sit \
                 up; 30-s holds (`--preset thesis-19s`: the thesis' 19-s simulation)"
            }
            Maneuver::Semont => {
                "Semont maneuver: head 45 deg toward the healthy side, drop onto the \
                 affected side, fast 180-deg swing onto the other, sit up; 30-s holds \
                 (`--param affected_below_deg=20 --param healthy_below_deg=20`: head below \
                 the horizontal, Obrist et al. 2016; `--preset semont-plus`)"
            }
            Maneuver::BbqRoll => {
                "BBQ (Lempert) roll for the horizontal canal: supine, three 90-deg rolls \
                 toward the healthy side, sit up; 30-s holds"
            }
            Maneuver::Gufoni => {
                "Gufoni maneuver (geotropic by default; `--param variant=apogeotropic`): lie \
                 on the healthy side, head 45 deg nose-down, sit up; 2-min holds"
            }
            Maneuver::Sham => {
                "Sham: lie straight back and sit up, no head turn (should reposition nothing)"
            }
            Maneuver::SupineRoll => {
                "Supine roll test for the horizontal canal: supine, head flexed 30 deg, \
                 turned 90 deg to the affected side, back, then to the healthy side; 45-s \
                 holds"
            }
            Maneuver::Yacovino => {
                "Yacovino maneuver for the anterior canal: head hanging 30 deg below the \
                 horizontal, chin to chest, sit up with the head flexed; 30-s holds"
            }
        }
    }

    /// The scripted clinical maneuver, for the maneuvers that are one.
    pub fn clinical(self) -> Option<ManeuverKind> {
        Some(match self {
            Maneuver::DixHallpike => ManeuverKind::DixHallpike,
            Maneuver::Epley => ManeuverKind::Epley,
            Maneuver::Semont => ManeuverKind::Semont,
            Maneuver::BbqRoll => ManeuverKind::BbqRoll,
            Maneuver::Gufoni => ManeuverKind::Gufoni,
            Maneuver::Sham => ManeuverKind::Sham,
            Maneuver::SupineRoll => ManeuverKind::SupineRoll,
            Maneuver::Yacovino => ManeuverKind::Yacovino,
            Maneuver::FlexionExtension | Maneuver::Postures | Maneuver::SixPosition => return None,
        })
    }

    /// The clinical maneuver with `opts`, about a pivot `pivot_radius_m` below the
    /// sensor.
    pub fn clinical_motion(
        self,
        opts: &ManeuverOptions,
        pivot_radius_m: f64,
    ) -> Result<Option<KeyframeMotion>, SynthError> {
        let Some(kind) = self.clinical() else {
            return Ok(None);
        };
        let side = opts.side.unwrap_or(Side::Right);
        let spec = ManeuverSpec::from_pairs(kind, side, opts.preset.as_deref(), &opts.params)?;
        let m = spec.build()?;
        Ok(Some(m.with_pivot_offset(Vector::new(
            0.0,
            0.0,
            pivot_radius_m,
        ))))
    }

    /// The Euler-keyframed test movements (flexion-extension, postures, six-position);
    /// `None` for the clinical maneuvers ([`Maneuver::clinical_motion`]).
    pub fn trajectory(self, pivot_radius_m: f64) -> Option<KeyframeTrajectory> {
        let p = |t: f64, yaw: f64, pitch: f64, roll: f64| {
            (
                t,
                Posture {
                    yaw_deg: yaw,
                    pitch_deg: pitch,
                    roll_deg: roll,
                },
            )
        };
        let (keys, offset) = match self {
            // Positive pitch is flexion (nose down); the movement starts backward.
            Maneuver::FlexionExtension => (
                vec![
                    p(0.0, 0.0, 0.0, 0.0),
                    p(0.3, 0.0, 0.0, 0.0),
                    p(1.2, 0.0, -40.0, 0.0),
                    p(3.2, 0.0, 52.0, 0.0),
                    p(4.6, 0.0, 0.0, 0.0),
                    p(5.5, 0.0, 0.0, 0.0),
                ],
                Vector::new(0.0, 0.0, pivot_radius_m),
            ),
            Maneuver::Postures => (
                vec![
                    p(0.0, 0.0, 0.0, 0.0),
                    p(3.0, 0.0, 0.0, 0.0),
                    p(5.0, 0.0, 30.0, 0.0),
                    p(8.0, 0.0, 30.0, 0.0),
                    p(10.0, 0.0, -30.0, 0.0),
                    p(13.0, 0.0, -30.0, 0.0),
                    p(15.0, 0.0, 0.0, 30.0),
                    p(18.0, 0.0, 0.0, 30.0),
                    p(20.0, 0.0, 0.0, -30.0),
                    p(23.0, 0.0, 0.0, -30.0),
                    p(25.0, 45.0, 0.0, 0.0),
                    p(28.0, 45.0, 0.0, 0.0),
                    p(31.0, 45.0, -60.0, 0.0),
                    p(36.0, 45.0, -60.0, 0.0),
                    p(39.0, 0.0, 0.0, 0.0),
                    p(42.0, 0.0, 0.0, 0.0),
                ],
                Vector::new(0.0, 0.0, pivot_radius_m),
            ),
            Maneuver::SixPosition => (
                vec![
                    p(0.0, 0.0, 0.0, 0.0), // +z up
                    p(4.0, 0.0, 0.0, 0.0),
                    p(6.0, 0.0, -90.0, 0.0), // +x up
                    p(10.0, 0.0, -90.0, 0.0),
                    p(13.0, 0.0, 90.0, 0.0), // -x up
                    p(17.0, 0.0, 90.0, 0.0),
                    p(19.0, 0.0, 0.0, 90.0), // +y up
                    p(23.0, 0.0, 0.0, 90.0),
                    p(26.0, 0.0, 0.0, -90.0), // -y up
                    p(30.0, 0.0, 0.0, -90.0),
                    p(33.0, 0.0, 0.0, -180.0), // -z up
                    p(37.0, 0.0, 0.0, -180.0),
                ],
                Vector::zeros(),
            ),
            _ => return None,
        };
        Some(KeyframeTrajectory {
            keys,
            offset_m: offset,
        })
    }
}

/// Where the kinematics of a synthetic recording come from.
enum Source {
    Euler(KeyframeTrajectory),
    Clinical(KeyframeMotion),
}

impl Source {
    fn duration_s(&self) -> f64 {
        match self {
            Source::Euler(t) => t.duration_s(),
            Source::Clinical(m) => m.duration_s(),
        }
    }

    fn sample(&self, t_s: f64) -> KinematicSample {
        match self {
            Source::Euler(t) => kinematics::sample(t, t_s),
            Source::Clinical(m) => {
                let s = m.state(t_s);
                KinematicSample {
                    t_s,
                    rotation: s.rotation,
                    omega_rad_s: s.omega_rad_s,
                    specific_force_mps2: s.specific_force_mps2,
                }
            }
        }
    }

    /// The truth's pendulum angle: the Euler pitch of the test movements, the pitch of
    /// the up-vector (rad) for the clinical maneuvers.
    fn angle_rad(&self, t_s: f64) -> f64 {
        match self {
            Source::Euler(t) => t.angles_rad(t_s).1,
            Source::Clinical(m) => {
                let up = kinematics::up_in_head(&m.state(t_s).rotation);
                (-up[0]).atan2((up[1] * up[1] + up[2] * up[2]).sqrt())
            }
        }
    }
}

/// How the synthetic sensor converts specific force to output. `Default` is a
/// noiseless, perfectly calibrated analog sensor at 200 Hz.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorModel {
    /// Sample rate, Hz. Default 200 (the thesis' BIOPAC rate).
    pub rate_hz: f64,
    /// Output unit: volts (BIOPAC-style analog) or g.
    pub acc_unit: AccUnit,
    /// Nominal zero-g output, V. Default 1.5 V and nominal sensitivity 0.300 V/g:
    /// an ADXL335-class analog triaxial accelerometer at a 3 V supply (Analog
    /// Devices ADXL335 datasheet, typical values), saturating at the 0-3 V rails.
    pub zero_g_v: f64,
    pub v_per_g: f64,
    /// Bound of the per-axis offset error, g; each axis draws uniformly from
    /// [-bound, bound] with `seed`.
    pub offset_error_g: f64,
    /// Bound of the per-axis relative gain error (0.03 = 3 %), drawn like the offset.
    pub gain_error: f64,
    /// White noise standard deviation per axis, g.
    pub noise_g: f64,
    /// Offset drift, g/s, the same on each axis.
    pub drift_g_per_s: f64,
    /// Also write gyroscope columns (deg/s).
    pub gyro: bool,
    /// Gyro white noise standard deviation, deg/s.
    pub gyro_noise_dps: f64,
    /// Seed of the error draws and the noise.
    pub seed: u64,
}

impl Default for SensorModel {
    fn default() -> Self {
        Self {
            rate_hz: 200.0,
            acc_unit: AccUnit::Volts,
            zero_g_v: 1.5,
            v_per_g: 0.3,
            offset_error_g: 0.0,
            gain_error: 0.0,
            noise_g: 0.0,
            drift_g_per_s: 0.0,
            gyro: false,
            gyro_noise_dps: 0.0,
            seed: 1,
        }
    }
}

/// Ground truth for one sample.
#[derive(Clone, Copy, Debug)]
pub struct TruthRow {
    pub t_s: f64,
    pub pitch_deg: f64,
    pub roll_deg: f64,
    pub up: [f64; 3],
    pub q: [f64; 4],
    pub omega_rad_s: [f64; 3],
    /// Planar-pendulum angle (pitch about the pivot), its rate and acceleration.
    pub angle_rad: f64,
    pub angvel_rad_s: f64,
    pub angacc_rad_s2: f64,
    /// Specific force at the sensor in the head frame, m/s^2 (what a perfect
    /// accelerometer would read).
    pub specific_force_mps2: [f64; 3],
}

/// The sensor errors actually drawn, reported so that users and tests can compare a
/// calibration against them.
#[derive(Clone, Debug, PartialEq)]
pub struct DrawnErrors {
    pub offset_g: [f64; 3],
    pub gain: [f64; 3],
}

/// A synthetic recording with its truth.
pub struct Synthetic {
    pub recording: Recording,
    pub truth: Vec<TruthRow>,
    pub errors: DrawnErrors,
}

/// Why a synthetic recording could not be made, or a truth file read back.
#[derive(Debug, thiserror::Error)]
pub enum SynthError {
    /// A sample rate outside (0, 10000] Hz.
    #[error("--rate-hz {rate_hz} is out of range: use a rate in (0, 10000] Hz")]
    Rate {
        /// The rate given, Hz.
        rate_hz: f64,
    },
    /// Clinical-maneuver options given for a test movement.
    #[error(
        "--side, --hold-s, --transition-s, --preset and --param apply to the clinical \
         maneuvers ({}), not to {}",
        ManeuverKind::ALL.map(|k| k.name()).join(", "),
        maneuver.name()
    )]
    NotClinical {
        /// The test movement.
        maneuver: Maneuver,
    },
    /// The clinical maneuver's preset or parameters were refused (the message names
    /// the maneuver and the parameter).
    #[error(transparent)]
    Maneuver(#[from] ManeuverError),
    /// A noise level that no normal distribution has.
    #[error(transparent)]
    Noise(#[from] rand_distr::NormalError),
    /// An output unit the sensor model cannot produce.
    #[error("synthetic output in {} is not supported: use --acc-unit V or g", unit.name())]
    Unit {
        /// The unit asked for.
        unit: AccUnit,
    },
    /// A truth file that cannot be opened or is not valid CSV.
    #[error("{}: {source}", path.display())]
    TruthCsv {
        /// The truth file.
        path: PathBuf,
        /// The CSV reader's error.
        #[source]
        source: csv::Error,
    },
    /// A field of a truth file that is not a number.
    #[error(
        "{}, line {line}, column {column}: `{text}` is not a number: {source}\n  hint: a \
         truth file holds only numbers, as `vestib synth` writes it",
        path.display()
    )]
    TruthNumber {
        /// The truth file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column (field) number.
        column: usize,
        /// The field.
        text: String,
        /// Why the field is not a number.
        #[source]
        source: std::num::ParseFloatError,
    },
    /// A row of a truth file without the 19 fields [`write_truth`] writes.
    #[error(
        "{}, line {line}: expected 19 fields, found {found}\n  hint: a truth file has the \
         19 columns `vestib synth` writes (t_s, pitch_deg, ..., f_z_mps2)",
        path.display()
    )]
    TruthFields {
        /// The truth file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// Fields in the row.
        found: usize,
    },
}

/// Generates the recording of `maneuver` (clinical maneuvers with their defaults, right
/// side) as `sensor` sees it.
pub fn synthesize(
    maneuver: Maneuver,
    sensor: &SensorModel,
    pivot_radius_m: f64,
) -> Result<Synthetic, SynthError> {
    synthesize_with(
        maneuver,
        &ManeuverOptions::default(),
        sensor,
        pivot_radius_m,
    )
}

/// As [`synthesize`], with the options of a clinical maneuver.
pub fn synthesize_with(
    maneuver: Maneuver,
    opts: &ManeuverOptions,
    sensor: &SensorModel,
    pivot_radius_m: f64,
) -> Result<Synthetic, SynthError> {
    if !(sensor.rate_hz > 0.0 && sensor.rate_hz <= 10_000.0) {
        return Err(SynthError::Rate {
            rate_hz: sensor.rate_hz,
        });
    }
    let source = match maneuver.trajectory(pivot_radius_m) {
        Some(traj) => {
            if !opts.is_empty() {
                return Err(SynthError::NotClinical { maneuver });
            }
            Source::Euler(traj)
        }
        None => Source::Clinical(
            maneuver
                .clinical_motion(opts, pivot_radius_m)?
                .expect("a maneuver is either a test movement or clinical"),
        ),
    };
    let mut rng = rand::rngs::StdRng::seed_from_u64(sensor.seed);
    let mut draw = |bound: f64| {
        if bound > 0.0 {
            rng.gen_range(-bound..=bound)
        } else {
            0.0
        }
    };
    let offset_g = [
        draw(sensor.offset_error_g),
        draw(sensor.offset_error_g),
        draw(sensor.offset_error_g),
    ];
    let gain = [
        draw(sensor.gain_error),
        draw(sensor.gain_error),
        draw(sensor.gain_error),
    ];
    let noise = Normal::new(0.0, sensor.noise_g.max(0.0))?;
    let gnoise = Normal::new(0.0, sensor.gyro_noise_dps.max(0.0))?;
    let n = (source.duration_s() * sensor.rate_hz).floor() as usize + 1;
    let g0 = STANDARD_GRAVITY_MPS2 as f64;
    let (unit_scale, unit_offset, rails) = match sensor.acc_unit {
        AccUnit::Volts => (
            sensor.v_per_g,
            sensor.zero_g_v,
            Some((0.0, 2.0 * sensor.zero_g_v)),
        ),
        AccUnit::G => (1.0, 0.0, None),
        unit => return Err(SynthError::Unit { unit }),
    };
    let mut rec = Recording {
        meta: RecordingMeta {
            rate_hz: Some(sensor.rate_hz),
            acc_unit: Some(sensor.acc_unit),
            gyro_unit: sensor.gyro.then_some(GyroUnit::DegPerS),
            acc_offset: Some([unit_offset; 3]),
            acc_sensitivity: Some([unit_scale; 3]),
            acc_full_scale: rails,
            placement: Some("+x,+y,+z".into()),
            pivot_radius_m: Some(pivot_radius_m),
            extra: match &source {
                Source::Euler(_) => vec![
                    ("synthetic".into(), maneuver.name().into()),
                    ("seed".into(), sensor.seed.to_string()),
                ],
                Source::Clinical(m) => vec![
                    ("synthetic".into(), maneuver.name().into()),
                    ("motion".into(), m.describe()),
                    ("seed".into(), sensor.seed.to_string()),
                ],
            },
        },
        gyro: sensor.gyro.then(Vec::new),
        ..Default::default()
    };
    let mut truth = Vec::with_capacity(n);
    let mut rng = rand::rngs::StdRng::seed_from_u64(sensor.seed.wrapping_add(0x9e37_79b9));
    for i in 0..n {
        let t = i as f64 / sensor.rate_hz;
        let k = source.sample(t);
        let f = k.specific_force_mps2;
        let mut raw = [0.0; 3];
        for a in 0..3 {
            let g_true = f[a] / g0;
            let off = offset_g[a] + sensor.drift_g_per_s * t;
            let reading_g = g_true * (1.0 + gain[a]) + off + noise.sample(&mut rng);
            let mut v = unit_offset + unit_scale * reading_g;
            if let Some((lo, hi)) = rails {
                v = v.clamp(lo, hi);
            }
            // 0.1 uV / 1e-7 g resolution keeps files short without visible loss.
            raw[a] = (v * 1e7).round() / 1e7;
        }
        rec.t_s.push((t * 1e6).round() / 1e6);
        rec.acc.push(raw);
        if let Some(gy) = rec.gyro.as_mut() {
            let w = k.omega_rad_s.map(|c| c.to_degrees());
            gy.push(core::array::from_fn(|a| {
                ((w[a] + gnoise.sample(&mut rng)) * 1e5).round() / 1e5
            }));
        }
        let r = &k.rotation;
        let up: [f64; 3] = kinematics::up_in_head(r).into();
        let p_rad = source.angle_rad(t);
        let h = 1e-3;
        let pa = |t: f64| source.angle_rad(t);
        truth.push(TruthRow {
            t_s: t,
            pitch_deg: (-up[0])
                .atan2((up[1] * up[1] + up[2] * up[2]).sqrt())
                .to_degrees(),
            roll_deg: up[1].atan2(up[2]).to_degrees(),
            up,
            q: wxyz(&quat_from_rotation(r)),
            omega_rad_s: k.omega_rad_s.into(),
            angle_rad: p_rad,
            angvel_rad_s: (pa(t + h) - pa(t - h)) / (2.0 * h),
            angacc_rad_s2: (pa(t + h) - 2.0 * p_rad + pa(t - h)) / (h * h),
            specific_force_mps2: f.into(),
        });
    }
    Ok(Synthetic {
        recording: rec,
        truth,
        errors: DrawnErrors { offset_g, gain },
    })
}

/// Writes the truth as CSV: `t_s, pitch_deg, roll_deg, up_x, up_y, up_z, q_w, q_x, q_y,
/// q_z, omega_x_rad_s, omega_y_rad_s, omega_z_rad_s, angle_rad, angvel_rad_s,
/// angacc_rad_s2, f_x_mps2, f_y_mps2, f_z_mps2`.
pub fn write_truth(path: &Path, truth: &[TruthRow]) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(
        w,
        "t_s,pitch_deg,roll_deg,up_x,up_y,up_z,q_w,q_x,q_y,q_z,omega_x_rad_s,omega_y_rad_s,\
         omega_z_rad_s,angle_rad,angvel_rad_s,angacc_rad_s2,f_x_mps2,f_y_mps2,f_z_mps2"
    )?;
    for r in truth {
        // 1e-6 deg, 1e-7 (unit vectors, rad) and 1e-6 m/s^2 resolve far below any
        // estimator error.
        write!(w, "{:.6},{:.6},{:.6}", r.t_s, r.pitch_deg, r.roll_deg)?;
        for v in r.up.iter().chain(&r.q).chain(&r.omega_rad_s) {
            write!(w, ",{v:.7}")?;
        }
        write!(
            w,
            ",{:.7},{:.6},{:.5}",
            r.angle_rad, r.angvel_rad_s, r.angacc_rad_s2
        )?;
        for v in &r.specific_force_mps2 {
            write!(w, ",{v:.6}")?;
        }
        writeln!(w)?;
    }
    w.flush()
}

/// Reads a truth CSV written by [`write_truth`] (for tests and comparisons).
pub fn read_truth(path: &Path) -> Result<Vec<TruthRow>, SynthError> {
    let csv_err = |source| SynthError::TruthCsv {
        path: path.to_path_buf(),
        source,
    };
    let mut rdr = csv::Reader::from_path(path).map_err(csv_err)?;
    let mut out = Vec::new();
    for (i, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(csv_err)?;
        let line = i + 2;
        let v: Vec<f64> = rec
            .iter()
            .enumerate()
            .map(|(k, text)| {
                text.parse::<f64>()
                    .map_err(|source| SynthError::TruthNumber {
                        path: path.to_path_buf(),
                        line,
                        column: k + 1,
                        text: text.to_string(),
                        source,
                    })
            })
            .collect::<Result<_, _>>()?;
        if v.len() != 19 {
            return Err(SynthError::TruthFields {
                path: path.to_path_buf(),
                line,
                found: v.len(),
            });
        }
        out.push(TruthRow {
            t_s: v[0],
            pitch_deg: v[1],
            roll_deg: v[2],
            up: [v[3], v[4], v[5]],
            q: [v[6], v[7], v[8], v[9]],
            omega_rad_s: [v[10], v[11], v[12]],
            angle_rad: v[13],
            angvel_rad_s: v[14],
            angacc_rad_s2: v[15],
            specific_force_mps2: [v[16], v[17], v[18]],
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flexion_extension_has_the_thesis_range_of_motion() {
        let s = synthesize(Maneuver::FlexionExtension, &SensorModel::default(), 0.2).unwrap();
        let pitch: Vec<f64> = s.truth.iter().map(|r| r.pitch_deg).collect();
        let min = pitch.iter().cloned().fold(f64::INFINITY, f64::min);
        let max = pitch.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        assert!(
            (min + 40.0).abs() < 1e-6 && (max - 52.0).abs() < 1e-6,
            "{min} {max}"
        );
        let t_min = s.truth.iter().find(|r| r.pitch_deg == min).unwrap().t_s;
        let t_max = s.truth.iter().find(|r| r.pitch_deg == max).unwrap().t_s;
        assert!((t_min - 1.2).abs() < 0.01 && (t_max - 3.2).abs() < 0.01);
        // At rest the sensor reads exactly +1 g on z: 1.5 V + 0.3 V.
        assert!((s.recording.acc[0][2] - 1.8).abs() < 1e-7);
        assert_eq!(s.recording.acc.len(), 1101);
    }

    #[test]
    fn errors_are_drawn_within_bounds_and_reproducible() {
        let m = SensorModel {
            offset_error_g: 0.05,
            gain_error: 0.03,
            noise_g: 0.01,
            ..Default::default()
        };
        let a = synthesize(Maneuver::SixPosition, &m, 0.0).unwrap();
        let b = synthesize(Maneuver::SixPosition, &m, 0.0).unwrap();
        assert_eq!(a.errors, b.errors);
        assert_eq!(a.recording.acc, b.recording.acc);
        assert!(a.errors.offset_g.iter().all(|o| o.abs() <= 0.05));
        assert!(a.errors.gain.iter().all(|g| g.abs() <= 0.03));
        assert!(a.errors.offset_g.iter().any(|o| o.abs() > 1e-3));
    }
}
