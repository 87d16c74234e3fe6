//! Raw sensor values -> m/s^2 and rad/s, and the six-position static calibration.
//!
//! Model per accelerometer axis: `acc_g = (raw - offset) / sensitivity`, where `offset`
//! is the raw reading at 0 g and `sensitivity` the raw change per g (V/g for an analog
//! BIOPAC-style sensor, counts/g for an ADC, 1 for a sensor that already reports g,
//! 1/9.80665 for one that reports m/s^2). Readings at or beyond the full-scale limits
//! are flagged [`SampleFlags::SATURATED`]; non-finite readings are flagged
//! [`SampleFlags::NON_FINITE`]. Neither stops the stream.

use crate::frame::AxisRemap;
use crate::math::{is_finite3, Vec3};
use crate::sample::{ImuSample, SampleFlags};
use crate::units::{AccUnit, GyroUnit};
use core::fmt;

/// Standard acceleration of gravity, m/s^2: exact by definition (3rd CGPM, 1901).
pub const STANDARD_GRAVITY_MPS2: f32 = 9.80665;

/// Offset and sensitivity of one accelerometer axis, in the raw unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisCalibration {
    /// Raw reading at 0 g (V, counts, g or m/s^2). Default 0.
    pub offset: f32,
    /// Raw change per g (V/g, counts/g, 1 for g, 9.80665 for m/s^2). Default 1.
    pub sensitivity: f32,
}

impl Default for AxisCalibration {
    fn default() -> Self {
        Self {
            offset: 0.0,
            sensitivity: 1.0,
        }
    }
}

/// Calibration of a raw sample into the head frame. `Copy + Default`; the default is a
/// sensor that reports g with its axes on the head frame. Memory: 52 bytes.
///
/// # Examples
///
/// An analog sensor at 0.3 V/g with 1.5 V at 0 g, on the head frame: 1.5 V is 0 m/s^2 and
/// 1.8 V is 1 g.
///
/// ```
/// use vestib_firmware::{Calibration, STANDARD_GRAVITY_MPS2};
///
/// let cal = Calibration::volts(1.5, 0.3, (0.0, 3.0));
/// let s = cal.apply(0.0, [1.5, 1.8, 1.5], None);
/// assert!(s.acc_mps2[0].abs() < 1e-6 && s.acc_mps2[2].abs() < 1e-6);
/// assert!((s.acc_mps2[1] - STANDARD_GRAVITY_MPS2).abs() < 1e-5);
/// assert!(s.flags.is_empty());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Calibration {
    /// Unit of the raw accelerometer values. Default [`AccUnit::G`].
    pub acc_unit: AccUnit,
    /// Per-axis offset and sensitivity, sensor axes x, y, z.
    pub acc: [AxisCalibration; 3],
    /// Raw full-scale limits (low, high) of the accelerometer; a reading at or beyond
    /// either is flagged saturated. Default: none (infinite).
    pub acc_full_scale: (f32, f32),
    /// Unit of the raw gyroscope values. Default deg/s.
    pub gyro_unit: GyroUnit,
    /// Gyroscope bias per sensor axis, in the gyro unit, subtracted before conversion.
    pub gyro_bias: Vec3,
    /// Sensor axes -> head frame. Default identity.
    pub remap: AxisRemap,
}

impl Default for Calibration {
    fn default() -> Self {
        Self {
            acc_unit: AccUnit::G,
            acc: [AxisCalibration::default(); 3],
            acc_full_scale: (f32::NEG_INFINITY, f32::INFINITY),
            gyro_unit: GyroUnit::DegPerS,
            gyro_bias: [0.0; 3],
            remap: AxisRemap::IDENTITY,
        }
    }
}

impl Calibration {
    /// A sensor whose output is already in `unit` (g or m/s^2): offset 0, unit gain.
    pub fn for_unit(unit: AccUnit) -> Self {
        let sensitivity = match unit {
            AccUnit::Mps2 => STANDARD_GRAVITY_MPS2,
            _ => 1.0,
        };
        Self {
            acc_unit: unit,
            acc: [AxisCalibration {
                offset: 0.0,
                sensitivity,
            }; 3],
            ..Self::default()
        }
    }

    /// An analog sensor read in volts: the same zero-g voltage and V/g on every axis,
    /// saturating at the supply rails `(low_v, high_v)`.
    pub fn volts(zero_g_v: f32, v_per_g: f32, rails_v: (f32, f32)) -> Self {
        Self {
            acc_unit: AccUnit::Volts,
            acc: [AxisCalibration {
                offset: zero_g_v,
                sensitivity: v_per_g,
            }; 3],
            acc_full_scale: rails_v,
            ..Self::default()
        }
    }

    /// Raw accelerometer reading (sensor axes, raw unit) -> specific force in m/s^2 in
    /// the head frame, with flags.
    pub fn acc_mps2(&self, raw: Vec3) -> (Vec3, SampleFlags) {
        let mut flags = SampleFlags::NONE;
        if !is_finite3(raw) {
            flags |= SampleFlags::NON_FINITE;
        }
        let (lo, hi) = self.acc_full_scale;
        let mut sensor = [0.0f32; 3];
        for i in 0..3 {
            if raw[i] <= lo || raw[i] >= hi {
                flags |= SampleFlags::SATURATED;
            }
            let c = self.acc[i];
            sensor[i] = (raw[i] - c.offset) / c.sensitivity * STANDARD_GRAVITY_MPS2;
        }
        (self.remap.apply(sensor), flags)
    }

    /// Raw gyroscope reading (sensor axes, gyro unit) -> rad/s in the head frame.
    pub fn gyro_rad_s(&self, raw: Vec3) -> (Vec3, SampleFlags) {
        let k = self.gyro_unit.to_rad_s();
        let sensor = [
            (raw[0] - self.gyro_bias[0]) * k,
            (raw[1] - self.gyro_bias[1]) * k,
            (raw[2] - self.gyro_bias[2]) * k,
        ];
        let flags = if is_finite3(raw) {
            SampleFlags::NONE
        } else {
            SampleFlags::GYRO_INVALID
        };
        (self.remap.apply(sensor), flags)
    }

    /// One raw sample -> calibrated [`ImuSample`] in the head frame.
    pub fn apply(&self, t_s: f64, acc_raw: Vec3, gyro_raw: Option<Vec3>) -> ImuSample {
        let (acc_mps2, mut flags) = self.acc_mps2(acc_raw);
        let gyro_rad_s = gyro_raw.map(|g| {
            let (w, f) = self.gyro_rad_s(g);
            flags |= f;
            w
        });
        ImuSample {
            t_s,
            acc_mps2,
            gyro_rad_s,
            flags,
        }
    }
}

/// Parameters of the six-position static calibration. `Copy + Default`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SixPositionParams {
    /// Nominal raw reading at 0 g, used only to tell which axis is vertical. Default 0.
    pub nominal_offset: f32,
    /// Nominal raw change per g, used to tell which axis is vertical and to scale the
    /// stillness threshold. Default 1 (a sensor reporting g).
    pub nominal_sensitivity: f32,
    /// Samples per stillness block. Default 100 (0.5 s at 200 Hz).
    pub block_len: u16,
    /// A block is still when every axis' standard deviation is below this, in g.
    /// Default 0.03 g (above the white noise of MEMS sensors at 200 Hz).
    pub max_std_g: f32,
    /// Minimum number of consecutive still blocks for a posture to count. Default 4.
    pub min_blocks: u16,
    /// The vertical axis must read at least this many g with the nominal offset and
    /// sensitivity, and each other axis at most half of it. Loose on purpose, since
    /// the nominal values are what calibration corrects. Default 0.5 g.
    pub min_vertical_g: f32,
}

impl Default for SixPositionParams {
    fn default() -> Self {
        Self {
            nominal_offset: 0.0,
            nominal_sensitivity: 1.0,
            block_len: 100,
            max_std_g: 0.03,
            min_blocks: 4,
            min_vertical_g: 0.5,
        }
    }
}

#[derive(Clone, Copy, Debug, Default)]
struct Moments {
    n: u32,
    sum: [f64; 3],
    sum_sq: [f64; 3],
}

impl Moments {
    fn push(&mut self, v: Vec3) {
        self.n += 1;
        for i in 0..3 {
            let x = v[i] as f64;
            self.sum[i] += x;
            self.sum_sq[i] += x * x;
        }
    }
    fn merge(&mut self, o: &Moments) {
        self.n += o.n;
        for i in 0..3 {
            self.sum[i] += o.sum[i];
            self.sum_sq[i] += o.sum_sq[i];
        }
    }
    fn mean(&self) -> [f64; 3] {
        let n = self.n.max(1) as f64;
        [self.sum[0] / n, self.sum[1] / n, self.sum[2] / n]
    }
    fn max_std(&self) -> f64 {
        let n = self.n.max(1) as f64;
        let mut worst = 0.0f64;
        for i in 0..3 {
            let m = self.sum[i] / n;
            let var = (self.sum_sq[i] / n - m * m).max(0.0);
            worst = worst.max(libm::sqrt(var));
        }
        worst
    }
}

/// Streaming six-position static calibration: feed raw accelerometer readings while the
/// sensor is placed still with each axis pointing up and then down (any order); still
/// segments are detected, classified by which axis is vertical, and averaged. Then
/// per axis `offset = (r_up + r_down) / 2` and `sensitivity = (r_up - r_down) / 2`
/// (raw units per g), the standard model without cross-axis terms (e.g. Analog Devices
/// AN-1057; Skog & Handel 2006 describe the full version). Memory: 472 bytes.
///
/// # Examples
///
/// A sensor with 1.5 V at 0 g and 0.3 V/g on every axis, held still with each axis up and
/// then down: the solver finds both numbers.
///
/// ```
/// use vestib_firmware::calibrate::{SixPositionCalibrator, SixPositionParams};
///
/// let params = SixPositionParams {
///     nominal_offset: 1.5,
///     nominal_sensitivity: 0.3,
///     block_len: 10,
///     min_blocks: 2,
///     ..Default::default()
/// };
/// let mut cal = SixPositionCalibrator::new(params);
/// for posture in 0..6 {
///     let mut raw = [1.5f32; 3];
///     raw[posture / 2] += if posture % 2 == 0 { 0.3 } else { -0.3 };
///     for _ in 0..20 {
///         cal.push(raw);
///     }
/// }
/// cal.finish_segment();
/// for axis in cal.solve().unwrap() {
///     assert!((axis.offset - 1.5).abs() < 1e-5 && (axis.sensitivity - 0.3).abs() < 1e-5);
/// }
/// ```
#[derive(Clone, Debug)]
pub struct SixPositionCalibrator {
    params: SixPositionParams,
    block: Moments,
    segment: Moments,
    segment_blocks: u16,
    /// Index `2 * axis + (0 for +, 1 for -)`.
    postures: [Moments; 6],
    rejected_segments: u16,
}

/// Why a six-position calibration could not be computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SixPositionError {
    /// Postures not yet seen.
    MissingPostures {
        /// Bit mask over `+x -x +y -y +z -z` up (bit 0 = +x up), set for each posture
        /// missing.
        mask: u8,
    },
    /// Up and down readings of an axis coincide, so its gain is zero.
    DegenerateAxis {
        /// The sensor axis: 0 = x, 1 = y, 2 = z.
        axis: u8,
    },
}

impl fmt::Display for SixPositionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::MissingPostures { mask } => {
                write!(f, "still postures missing:")?;
                for (i, name) in ["+x", "-x", "+y", "-y", "+z", "-z"].iter().enumerate() {
                    if mask & (1 << i) != 0 {
                        write!(f, " {name} up")?;
                    }
                }
                write!(f, "; hold the sensor still (>= min_blocks blocks) in each")
            }
            Self::DegenerateAxis { axis } => write!(
                f,
                "axis {} reads the same pointing up and down; check the sensor wiring",
                ['x', 'y', 'z'][*axis as usize]
            ),
        }
    }
}

impl core::error::Error for SixPositionError {}

impl SixPositionCalibrator {
    /// A calibrator that has seen no readings yet.
    pub fn new(params: SixPositionParams) -> Self {
        Self {
            params,
            block: Moments::default(),
            segment: Moments::default(),
            segment_blocks: 0,
            postures: [Moments::default(); 6],
            rejected_segments: 0,
        }
    }

    /// Feeds one raw reading (sensor axes, raw unit). Non-finite readings are ignored.
    pub fn push(&mut self, raw: Vec3) {
        if !is_finite3(raw) {
            return;
        }
        self.block.push(raw);
        if self.block.n < self.params.block_len as u32 {
            return;
        }
        let block = core::mem::take(&mut self.block);
        let still = block.max_std()
            < (self.params.max_std_g * self.params.nominal_sensitivity.abs()) as f64;
        let same_posture = self.segment_blocks > 0
            && self.posture_of(&self.segment) == self.posture_of(&block)
            && self.posture_of(&block).is_some();
        if still && (self.segment_blocks == 0 || same_posture) {
            self.segment.merge(&block);
            self.segment_blocks += 1;
        } else {
            self.close_segment();
            if still {
                self.segment = block;
                self.segment_blocks = 1;
            }
        }
    }

    /// Ends the current still segment (call at the end of the data).
    pub fn finish_segment(&mut self) {
        self.close_segment();
    }

    fn close_segment(&mut self) {
        if self.segment_blocks >= self.params.min_blocks {
            match self.posture_of(&self.segment) {
                Some(p) => self.postures[p].merge(&self.segment),
                None => self.rejected_segments = self.rejected_segments.saturating_add(1),
            }
        }
        self.segment = Moments::default();
        self.segment_blocks = 0;
    }

    /// Which of the six postures a set of readings is in, if any.
    fn posture_of(&self, m: &Moments) -> Option<usize> {
        let mean = m.mean();
        let p = &self.params;
        let g: [f64; 3] = core::array::from_fn(|i| {
            (mean[i] - p.nominal_offset as f64) / p.nominal_sensitivity as f64
        });
        let (axis, _) = g.iter().enumerate().fold((0, 0.0f64), |best, (i, v)| {
            if v.abs() > best.1 {
                (i, v.abs())
            } else {
                best
            }
        });
        let vertical = g[axis];
        let max_other = 0.5 * vertical.abs();
        let others_ok = (0..3)
            .filter(|&i| i != axis)
            .all(|i| g[i].abs() <= max_other);
        if vertical.abs() >= p.min_vertical_g as f64 && others_ok {
            Some(2 * axis + usize::from(vertical < 0.0))
        } else {
            None
        }
    }

    /// Number of still segments that were long enough but matched no posture.
    pub fn rejected_segments(&self) -> u16 {
        self.rejected_segments
    }

    /// Bit mask of postures seen so far (bit 0 = +x up ... bit 5 = -z up).
    pub fn seen_mask(&self) -> u8 {
        let mut mask = 0;
        for (i, m) in self.postures.iter().enumerate() {
            if m.n > 0 {
                mask |= 1 << i;
            }
        }
        mask
    }

    /// The per-axis offset and sensitivity, once all six postures were seen.
    pub fn solve(&self) -> Result<[AxisCalibration; 3], SixPositionError> {
        let missing = !self.seen_mask() & 0x3f;
        if missing != 0 {
            return Err(SixPositionError::MissingPostures { mask: missing });
        }
        let mut out = [AxisCalibration::default(); 3];
        for (axis, cal) in out.iter_mut().enumerate() {
            let up = self.postures[2 * axis].mean()[axis];
            let down = self.postures[2 * axis + 1].mean()[axis];
            let sensitivity = (up - down) / 2.0;
            if sensitivity.abs() < 1e-12 {
                return Err(SixPositionError::DegenerateAxis { axis: axis as u8 });
            }
            *cal = AxisCalibration {
                offset: ((up + down) / 2.0) as f32,
                sensitivity: sensitivity as f32,
            };
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn volts_to_mps2_and_saturation() {
        let c = Calibration::volts(1.5, 0.3, (0.0, 3.0));
        let (a, f) = c.acc_mps2([1.5, 1.8, 1.2]);
        assert!(f.is_empty());
        assert!((a[0]).abs() < 1e-6);
        assert!((a[1] - STANDARD_GRAVITY_MPS2).abs() < 1e-5);
        assert!((a[2] + STANDARD_GRAVITY_MPS2).abs() < 1e-5);
        let (_, f) = c.acc_mps2([3.0, 1.5, 1.5]);
        assert!(f.contains(SampleFlags::SATURATED));
        let (_, f) = c.acc_mps2([f32::NAN, 1.5, 1.5]);
        assert!(f.contains(SampleFlags::NON_FINITE));
    }

    #[test]
    fn mps2_unit_is_identity() {
        let c = Calibration::for_unit(AccUnit::Mps2);
        let (a, _) = c.acc_mps2([1.0, -2.0, 9.0]);
        for (x, y) in a.iter().zip([1.0, -2.0, 9.0]) {
            assert!((x - y).abs() < 1e-6);
        }
    }

    /// Six still postures of a sensor with known offsets and gains, with a little
    /// deterministic noise and motion between postures: the solver recovers both.
    #[test]
    fn six_position_recovers_offset_and_gain() {
        let offset = [1.52f32, 1.47, 1.61];
        let sens = [0.31f32, 0.29, 0.305];
        let params = SixPositionParams {
            nominal_offset: 1.5,
            nominal_sensitivity: 0.3,
            ..Default::default()
        };
        let mut cal = SixPositionCalibrator::new(params);
        let mut k = 0u32;
        let mut noise = || {
            k = k.wrapping_mul(1664525).wrapping_add(1013904223);
            ((k >> 8) as f32 / (1u32 << 24) as f32 - 0.5) * 0.004
        };
        for posture in 0..6 {
            let axis = posture / 2;
            let sign = if posture % 2 == 0 { 1.0 } else { -1.0 };
            for _ in 0..600 {
                let mut g = [0.0f32; 3];
                g[axis] = sign;
                let raw = core::array::from_fn(|i| offset[i] + sens[i] * g[i] + noise());
                cal.push(raw);
            }
            // Turning the sensor over: large motion, not still.
            for j in 0..200 {
                let s = if j % 2 == 0 { 0.3 } else { -0.3 };
                cal.push([1.5 + s, 1.5 - s, 1.5 + s]);
            }
        }
        cal.finish_segment();
        let solved = cal.solve().unwrap();
        for i in 0..3 {
            assert!((solved[i].offset - offset[i]).abs() < 1e-3, "{solved:?}");
            assert!((solved[i].sensitivity - sens[i]).abs() < 1e-3, "{solved:?}");
        }
    }

    #[test]
    fn six_position_reports_missing_postures() {
        let mut cal = SixPositionCalibrator::new(SixPositionParams::default());
        for _ in 0..1000 {
            cal.push([0.0, 0.0, 1.0]);
        }
        cal.finish_segment();
        assert_eq!(
            cal.solve(),
            Err(SixPositionError::MissingPostures { mask: 0b10_1111 })
        );
    }
}
