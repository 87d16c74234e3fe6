//! Head motion from samples: orientation, angular velocity and specific force at given
//! times, interpolated.
//!
//! Between two samples the orientation follows the slerp `R_i exp(tau log(R_i^T
//! R_i+1))`, the angular velocity and the specific force are linear in time, and the
//! angular acceleration is the derivative of the interpolated angular velocity (constant
//! over the interval). Times are taken relative to the first sample: the motion starts
//! at t = 0 ([`SampledMotion::start_time_s`] keeps the original origin).
//!
//! Two ways in: [`SampledMotion::new`] from full samples (e.g. an orientation
//! estimator's output on a recording), and [`SampledMotion::from_omega_csv`] from a CSV
//! of head-frame angular velocity, integrated from upright with the exact exponential
//! map; the specific force is then gravity only (rotation about the labyrinth).
//!
//! The CSV: a header `t_s,wx,wy,wz` (required), one sample per line, times in seconds
//! and increasing, rates in deg/s or rad/s ([`AngularUnit`]); `#` lines are comments.

use super::kinematics;
use super::{HeadMotion, HeadState};
use crate::constants::STANDARD_GRAVITY_MPS2;
use crate::math::{exp_map, log_map, orthonormality_error, Rotation, UnitQuat, Vector};
use crate::UnknownName;
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;
use std::path::Path;
use thiserror::Error;

/// Unit of angular-velocity values in a file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum AngularUnit {
    /// Degrees per second: `deg/s` (`dps` also parses).
    #[serde(rename = "deg/s")]
    DegPerS,
    /// Radians per second: `rad/s`.
    #[serde(rename = "rad/s")]
    RadPerS,
}

impl AngularUnit {
    pub(crate) fn to_rad_s(self, v: f64) -> f64 {
        match self {
            AngularUnit::DegPerS => v.to_radians(),
            AngularUnit::RadPerS => v,
        }
    }
}

impl std::str::FromStr for AngularUnit {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, UnknownName> {
        match s.trim().to_ascii_lowercase().as_str() {
            "deg/s" | "dps" => Ok(AngularUnit::DegPerS),
            "rad/s" => Ok(AngularUnit::RadPerS),
            _ => Err(UnknownName {
                what: "an angular-velocity unit",
                given: s.into(),
                choices: "deg/s or rad/s",
            }),
        }
    }
}

/// The header an angular-velocity CSV must start with.
pub(crate) const OMEGA_CSV_HEADER: [&str; 4] = ["t_s", "wx", "wy", "wz"];

/// Why a sampled motion could not be read or built. `name` is the motion's name (for
/// a CSV, its path).
#[derive(Debug, Error)]
pub enum SampledError {
    /// The file could not be opened or read.
    #[error("{file}: cannot read: {error}")]
    Io {
        /// The file's path.
        file: String,
        /// The I/O error.
        error: std::io::Error,
    },
    /// A line of the CSV is malformed (header, field count, a number, a time).
    #[error("{file}, line {line}: {problem}")]
    Line {
        /// The file's path.
        file: String,
        /// The line, from 1 (0 if the CSV reader gave no position).
        line: u64,
        /// What is wrong, and what to give instead.
        problem: LineProblem,
    },
    /// There are no samples.
    #[error("{name}: no samples: give at least one")]
    Empty {
        /// The motion's name.
        name: String,
    },
    /// A sample's time is not after the previous sample's (or is NaN).
    #[error(
        "{name}, sample {index}: time {t_s} s is not after the previous sample's \
         {prev_s} s: times must increase"
    )]
    TimeNotIncreasing {
        /// The motion's name.
        name: String,
        /// The sample's index, from 0.
        index: usize,
        /// Its time, s.
        t_s: f64,
        /// The previous sample's time, s.
        prev_s: f64,
    },
    /// A sample's orientation is not a rotation matrix.
    #[error("{name}, sample {index}: not a rotation (orthonormality error {error:e})")]
    NotARotation {
        /// The motion's name.
        name: String,
        /// The sample's index, from 0.
        index: usize,
        /// Largest deviation of `R^T R` from the identity and of `det R` from 1
        /// (dimensionless; at most 1e-6 is accepted).
        error: f64,
    },
    /// A sample's time, orientation, angular velocity or specific force is NaN or
    /// infinite.
    #[error("{name}, sample {index}: a value is not finite")]
    NonFinite {
        /// The motion's name.
        name: String,
        /// The sample's index, from 0.
        index: usize,
    },
    /// Time stamps and angular velocities differ in number.
    #[error("{name}: {t} time stamps but {omega} angular velocities")]
    LengthMismatch {
        /// The motion's name.
        name: String,
        /// The number of time stamps.
        t: usize,
        /// The number of angular velocities.
        omega: usize,
    },
    /// Head-motion estimates and calibrated samples differ in number.
    #[error(
        "{name}: {estimates} head-motion estimates but {samples} calibrated samples: give \
         one estimate per sample"
    )]
    EstimateCountMismatch {
        /// The motion's name.
        name: String,
        /// The number of estimates.
        estimates: usize,
        /// The number of calibrated samples.
        samples: usize,
    },
}

/// What is wrong with one line of an angular-velocity CSV (see the module
/// documentation for the format).
#[derive(Debug, Error)]
pub enum LineProblem {
    /// The first line holds numbers: the header is missing.
    #[error(
        "found numbers (`{found}`) where the header belongs: start the file with the \
         header `{}`",
        OMEGA_CSV_HEADER.join(",")
    )]
    MissingHeader {
        /// The first line's fields, comma-joined.
        found: String,
    },
    /// The header is not `t_s,wx,wy,wz`.
    #[error(
        "header `{found}`: expected `{}` (time s, then the head-frame angular velocity)",
        OMEGA_CSV_HEADER.join(",")
    )]
    WrongHeader {
        /// The header's fields, comma-joined.
        found: String,
    },
    /// A record does not have four fields.
    #[error("expected 4 fields (t_s, wx, wy, wz), found {found}")]
    FieldCount {
        /// The fields found.
        found: usize,
    },
    /// A field is not a finite number.
    #[error("field `{field}`: `{text}` is not a finite number")]
    NotANumber {
        /// The field's column (`t_s`, `wx`, `wy` or `wz`).
        field: &'static str,
        /// The field as written.
        text: String,
    },
    /// A time is not after the previous line's.
    #[error("time {t_s} s is not after the previous sample's {prev_s} s: times must increase")]
    TimeNotIncreasing {
        /// The line's time, s.
        t_s: f64,
        /// The previous sample's time, s.
        prev_s: f64,
    },
    /// The CSV reader failed on the line (e.g. text that is not UTF-8).
    #[error("{0}")]
    Csv(csv::Error),
}

/// One sample of a head motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionSample {
    /// Time, s.
    pub t_s: f64,
    /// Orientation, head -> earth.
    pub rotation: Rotation,
    /// Head-frame angular velocity, rad/s.
    pub omega_rad_s: Vector,
    /// Specific force at the labyrinth, head frame, m/s^2.
    pub specific_force_mps2: Vector,
}

impl MotionSample {
    /// A sample with the orientation as a unit quaternion.
    pub fn from_quat(
        t_s: f64,
        q: &UnitQuat,
        omega_rad_s: Vector,
        specific_force_mps2: Vector,
    ) -> Self {
        Self {
            t_s,
            rotation: q.to_rotation_matrix(),
            omega_rad_s,
            specific_force_mps2,
        }
    }
}

/// The head between two samples at `t_s` (in `a.t_s..=b.t_s`): the orientation along
/// the geodesic (`phi`: the rotation vector from `a` to `b` in `a`'s head frame, see
/// [`phi_between`]), angular velocity and specific force linear in time, so the
/// angular acceleration is constant. The one interpolation of sampled head motion:
/// [`SampledMotion`] (replay) and [`crate::live::LiveCanals`] (stream) both use it.
pub(crate) fn between(a: &MotionSample, b: &MotionSample, phi: &Vector, t_s: f64) -> HeadState {
    let dt = b.t_s - a.t_s;
    let tau = (t_s - a.t_s) / dt;
    let lerp = |x: &Vector, y: &Vector| x + (y - x) * tau;
    HeadState {
        t_s,
        rotation: a.rotation * exp_map(&(phi * tau)),
        omega_rad_s: lerp(&a.omega_rad_s, &b.omega_rad_s),
        alpha_rad_s2: (b.omega_rad_s - a.omega_rad_s) / dt,
        specific_force_mps2: lerp(&a.specific_force_mps2, &b.specific_force_mps2),
    }
}

/// The rotation vector from `a`'s orientation to `b`'s, in `a`'s head frame.
pub(crate) fn phi_between(a: &MotionSample, b: &MotionSample) -> Vector {
    log_map(&(a.rotation.inverse() * b.rotation))
}

/// Largest accepted orthonormality error of a sample's rotation.
const MAX_ORTHONORMALITY_ERROR: f64 = 1e-6;

/// A head motion interpolated between samples (see the module documentation).
#[derive(Clone, Debug)]
pub struct SampledMotion {
    name: String,
    start_time_s: f64,
    /// Samples with times relative to the first.
    samples: Vec<MotionSample>,
    /// Rotation vector from sample i to i + 1, head frame at i.
    phi: Vec<Vector>,
}

impl SampledMotion {
    /// From samples with increasing times.
    pub fn new(name: &str, samples: Vec<MotionSample>) -> Result<Self, SampledError> {
        let first = samples
            .first()
            .ok_or_else(|| SampledError::Empty { name: name.into() })?;
        let t0 = first.t_s;
        for (index, s) in samples.iter().enumerate() {
            let finite = s.t_s.is_finite()
                && s.rotation.matrix().iter().all(|c| c.is_finite())
                && s.omega_rad_s
                    .iter()
                    .chain(&s.specific_force_mps2)
                    .all(|c| c.is_finite());
            if !finite {
                return Err(SampledError::NonFinite {
                    name: name.into(),
                    index,
                });
            }
            let error = orthonormality_error(s.rotation.matrix());
            if error > MAX_ORTHONORMALITY_ERROR {
                return Err(SampledError::NotARotation {
                    name: name.into(),
                    index,
                    error,
                });
            }
            if index > 0 && s.t_s.partial_cmp(&samples[index - 1].t_s) != Some(Ordering::Greater) {
                return Err(SampledError::TimeNotIncreasing {
                    name: name.into(),
                    index,
                    t_s: s.t_s,
                    prev_s: samples[index - 1].t_s,
                });
            }
        }
        let samples: Vec<MotionSample> = samples
            .into_iter()
            .map(|s| MotionSample {
                t_s: s.t_s - t0,
                ..s
            })
            .collect();
        let phi = samples
            .windows(2)
            .map(|w| phi_between(&w[0], &w[1]))
            .collect();
        Ok(Self {
            name: name.into(),
            start_time_s: t0,
            samples,
            phi,
        })
    }

    /// From head-frame angular velocities (rad/s) at times `t_s`: orientation integrated
    /// from upright with the exponential map of each interval's mean angular velocity
    /// ([`kinematics::integrate_omega`]; exact for a fixed axis with a piecewise-linear
    /// rate), specific force = gravity in the head frame.
    pub(crate) fn from_omega(
        name: &str,
        t_s: &[f64],
        omega_rad_s: &[Vector],
    ) -> Result<Self, SampledError> {
        if t_s.len() != omega_rad_s.len() {
            return Err(SampledError::LengthMismatch {
                name: name.into(),
                t: t_s.len(),
                omega: omega_rad_s.len(),
            });
        }
        let rot = kinematics::integrate_omega(&Rotation::identity(), t_s, omega_rad_s);
        let samples = (0..t_s.len())
            .map(|i| MotionSample {
                t_s: t_s[i],
                rotation: rot[i],
                omega_rad_s: omega_rad_s[i],
                specific_force_mps2: rot[i].inverse_transform_vector(&Vector::new(
                    0.0,
                    0.0,
                    STANDARD_GRAVITY_MPS2,
                )),
            })
            .collect();
        Self::new(name, samples)
    }

    /// From an angular-velocity CSV file (see the module documentation).
    pub fn from_omega_csv(path: &Path, unit: AngularUnit) -> Result<Self, SampledError> {
        let file = std::fs::File::open(path).map_err(|error| SampledError::Io {
            file: path.display().to_string(),
            error,
        })?;
        Self::from_omega_reader(
            std::io::BufReader::new(file),
            &path.display().to_string(),
            unit,
        )
    }

    /// As [`Self::from_omega_csv`], from any reader; `file` names it in errors.
    pub(crate) fn from_omega_reader<R: std::io::Read>(
        reader: R,
        file: &str,
        unit: AngularUnit,
    ) -> Result<Self, SampledError> {
        let line_err = |line: u64, problem: LineProblem| SampledError::Line {
            file: file.into(),
            line,
            problem,
        };
        let csv_err = |e: csv::Error| {
            let line = e.position().map_or(0, |p| p.line());
            match e.kind() {
                csv::ErrorKind::Io(io) => SampledError::Io {
                    file: file.into(),
                    error: std::io::Error::new(io.kind(), io.to_string()),
                },
                _ => line_err(line, LineProblem::Csv(e)),
            }
        };
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(true)
            .flexible(true)
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_reader(reader);
        let header = rdr.headers().map_err(csv_err)?.clone();
        let header_line = header.position().map_or(1, |p| p.line());
        let names: Vec<String> = header.iter().map(|s| s.to_ascii_lowercase()).collect();
        if names.iter().all(|s| s.is_empty()) {
            return Err(SampledError::Empty { name: file.into() });
        }
        if names != OMEGA_CSV_HEADER {
            let numeric = header.iter().all(|s| s.parse::<f64>().is_ok());
            let found = header.iter().collect::<Vec<_>>().join(",");
            return Err(line_err(
                header_line,
                if numeric {
                    LineProblem::MissingHeader { found }
                } else {
                    LineProblem::WrongHeader { found }
                },
            ));
        }
        let (mut t, mut w) = (Vec::new(), Vec::new());
        for rec in rdr.records() {
            let rec = rec.map_err(csv_err)?;
            let line = rec.position().map_or(0, |p| p.line());
            if rec.len() != 4 {
                return Err(line_err(line, LineProblem::FieldCount { found: rec.len() }));
            }
            let mut v = [0.0; 4];
            for (i, field) in rec.iter().enumerate() {
                v[i] = field
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| {
                        line_err(
                            line,
                            LineProblem::NotANumber {
                                field: OMEGA_CSV_HEADER[i],
                                text: field.into(),
                            },
                        )
                    })?;
            }
            if let Some(&prev) = t.last() {
                if v[0] <= prev {
                    return Err(line_err(
                        line,
                        LineProblem::TimeNotIncreasing {
                            t_s: v[0],
                            prev_s: prev,
                        },
                    ));
                }
            }
            t.push(v[0]);
            w.push(Vector::new(
                unit.to_rad_s(v[1]),
                unit.to_rad_s(v[2]),
                unit.to_rad_s(v[3]),
            ));
        }
        if t.is_empty() {
            return Err(SampledError::Empty { name: file.into() });
        }
        Self::from_omega(file, &t, &w)
    }

    /// Time of the first sample in the input's clock, s.
    pub fn start_time_s(&self) -> f64 {
        self.start_time_s
    }

    /// The samples, times relative to the first.
    pub fn samples(&self) -> &[MotionSample] {
        &self.samples
    }
}

impl HeadMotion for SampledMotion {
    fn state(&self, t_s: f64) -> HeadState {
        let s = &self.samples;
        if s.len() == 1 {
            return HeadState {
                t_s,
                rotation: s[0].rotation,
                omega_rad_s: s[0].omega_rad_s,
                alpha_rad_s2: Vector::zeros(),
                specific_force_mps2: s[0].specific_force_mps2,
            };
        }
        let t = t_s.clamp(0.0, s[s.len() - 1].t_s);
        let i = s.partition_point(|x| x.t_s <= t).clamp(1, s.len() - 1) - 1;
        HeadState {
            t_s,
            ..between(&s[i], &s[i + 1], &self.phi[i], t)
        }
    }

    fn duration_s(&self) -> f64 {
        self.samples.last().map_or(0.0, |s| s.t_s)
    }

    fn describe(&self) -> String {
        format!(
            "sampled motion from {} ({} samples, {:.3} s)",
            self.name,
            self.samples.len(),
            self.duration_s()
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{angle_between, rot_z_deg};

    fn read(text: &str) -> Result<SampledMotion, SampledError> {
        SampledMotion::from_omega_reader(text.as_bytes(), "omega.csv", AngularUnit::DegPerS)
    }

    #[test]
    fn constant_rate_integrates_exactly() {
        let m = read("# a comment\nt_s,wx,wy,wz\n1.0,0,0,90\n1.5,0,0,90\n2.0,0,0,90\n").unwrap();
        assert_eq!(m.start_time_s(), 1.0);
        assert_eq!(m.duration_s(), 1.0);
        let r = m.state(1.0).rotation;
        assert!(angle_between(&r, &rot_z_deg(90.0)) < 1e-12);
        let mid = m.state(0.25).rotation;
        assert!(angle_between(&mid, &rot_z_deg(22.5)) < 1e-12);
        assert_eq!(m.state(0.3).alpha_rad_s2, Vector::zeros());
    }

    #[test]
    fn bad_files_name_the_line() {
        let cases = [
            (
                "t_s,wx,wy,wz\n0,0,0,0\n0.1,0,x,0\n",
                "omega.csv, line 3: field `wy`: `x`",
            ),
            (
                "t_s,wx,wy,wz\n0,0,0,0\n0.1,0,0\n",
                "omega.csv, line 3: expected 4 fields",
            ),
            (
                "t_s,wx,wy,wz\n0,0,0,0\n0,0,0,0\n",
                "omega.csv, line 3: time 0 s is not after",
            ),
            ("0,0,0,0\n0.1,0,0,0\n", "omega.csv, line 1: found numbers"),
            (
                "time,gx,gy,gz\n0,0,0,0\n",
                "omega.csv, line 1: header `time,gx,gy,gz`",
            ),
            (
                "# only\n# comments\nt_s,wx,wy,wz\n0,0,0,0\n0.1,0,inf,0\n",
                "omega.csv, line 5",
            ),
            ("t_s,wx,wy,wz\n", "omega.csv: no samples"),
            ("", "omega.csv: no samples"),
        ];
        for (text, want) in cases {
            let e = read(text).unwrap_err().to_string();
            assert!(e.starts_with(want), "{text:?}: {e}");
        }
    }

    #[test]
    fn line_problems_are_typed() {
        let e = read("t_s,wx,wy,wz\n0,0,0,0\n0.1,0,x,0\n").unwrap_err();
        assert!(
            matches!(&e, SampledError::Line { line: 3, problem: LineProblem::NotANumber { field: "wy", text }, .. }
                if text == "x"),
            "{e:?}"
        );
        // Text that is not UTF-8 is the CSV reader's error, with its position.
        let bytes: &[u8] = b"t_s,wx,wy,wz\n0,0,\xff,0\n";
        let e =
            SampledMotion::from_omega_reader(bytes, "omega.csv", AngularUnit::DegPerS).unwrap_err();
        assert!(
            matches!(
                &e,
                SampledError::Line {
                    line: 2,
                    problem: LineProblem::Csv(_),
                    ..
                }
            ),
            "{e:?}"
        );
        assert!(e.to_string().contains("invalid utf-8"), "{e}");
    }
}
