//! Frames and the axis remap that puts a sensor mounted any way onto the head frame.
//!
//! **Head frame** (Reid's frame as used by Della Santina et al. 2005): +x nasal
//! (forward), +y left, +z superior (up), right-handed. **Earth frame**: NWU, +z up,
//! +x north (for this crate: wherever the head's forward axis pointed at start, since
//! yaw is not observable without a magnetometer). Rotations follow the right-hand
//! rule, so positive pitch (about +y) is nose-down flexion and positive roll (about +x)
//! is right-ear-down.

use core::fmt;
use core::str::FromStr;

/// The names of the three axes, x, y, z: index 0, 1, 2 everywhere in vestib (sensor
/// axes, head axes, columns `ax, ay, az`).
pub const AXIS_NAMES: [&str; 3] = ["x", "y", "z"];

/// The index (0, 1, 2) of an axis name `x`, `y` or `z` (case-insensitive, trimmed).
pub fn axis_index(name: &str) -> Option<usize> {
    let n = name.trim();
    AXIS_NAMES.iter().position(|a| a.eq_ignore_ascii_case(n))
}

/// One axis of the sensor with a sign: `+x`, `-z`, ...
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SignedAxis {
    /// The sensor axis: 0 = x, 1 = y, 2 = z.
    pub axis: u8,
    /// The axis is reversed: its component is negated.
    pub negative: bool,
}

impl SignedAxis {
    /// The sensor's +x axis.
    pub const PLUS_X: Self = Self {
        axis: 0,
        negative: false,
    };
    /// The sensor's +y axis.
    pub const PLUS_Y: Self = Self {
        axis: 1,
        negative: false,
    };
    /// The sensor's +z axis.
    pub const PLUS_Z: Self = Self {
        axis: 2,
        negative: false,
    };

    /// The component of `v` along this signed axis.
    #[inline]
    pub fn pick(self, v: [f32; 3]) -> f32 {
        let x = v[self.axis as usize];
        if self.negative {
            -x
        } else {
            x
        }
    }

    fn parse(s: &str, position: usize) -> Result<Self, RemapError> {
        let s = s.trim();
        let (negative, name) = match s.as_bytes().first() {
            Some(b'+') => (false, &s[1..]),
            Some(b'-') => (true, &s[1..]),
            _ => (false, s),
        };
        let axis = match axis_index(name) {
            Some(i) if name.len() == 1 => i as u8,
            _ => return Err(RemapError::BadAxis { position }),
        };
        Ok(Self { axis, negative })
    }
}

impl fmt::Display for SignedAxis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let sign = if self.negative { '-' } else { '+' };
        write!(f, "{sign}{}", AXIS_NAMES[self.axis as usize])
    }
}

/// Maps sensor axes onto the head frame: `head[i] = sensor axis remap[i]`. Written as
/// three signed sensor axes for head x, y, z, e.g. `+x,-z,+y` means head x = sensor x,
/// head y = -sensor z, head z = sensor y. Must be a proper rotation (a permutation with
/// signs whose determinant is +1), so a mirrored mount is rejected rather than silently
/// turning every rotation the wrong way. Memory: 6 bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AxisRemap(pub [SignedAxis; 3]);

impl Default for AxisRemap {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl AxisRemap {
    /// A sensor whose axes are already the head frame's: `+x,+y,+z`.
    pub const IDENTITY: Self = Self([SignedAxis::PLUS_X, SignedAxis::PLUS_Y, SignedAxis::PLUS_Z]);

    /// Parses `+x,-z,+y` style text (signs optional for `+`, case-insensitive).
    pub fn parse(s: &str) -> Result<Self, RemapError> {
        let mut out = [SignedAxis::PLUS_X; 3];
        let mut n = 0;
        for (i, part) in s.split(',').enumerate() {
            if i >= 3 {
                return Err(RemapError::Count);
            }
            out[i] = SignedAxis::parse(part, i)?;
            n += 1;
        }
        if n != 3 {
            return Err(RemapError::Count);
        }
        let remap = Self(out);
        remap.validate()?;
        Ok(remap)
    }

    /// Checks that every sensor axis is used once and the result is not a mirror image.
    pub fn validate(&self) -> Result<(), RemapError> {
        let a = self.0;
        for i in 0..3 {
            for j in (i + 1)..3 {
                if a[i].axis == a[j].axis {
                    return Err(RemapError::RepeatedAxis { axis: a[i].axis });
                }
            }
        }
        if self.determinant() < 0 {
            return Err(RemapError::Mirrored);
        }
        Ok(())
    }

    fn determinant(&self) -> i32 {
        let mut m = [[0i32; 3]; 3];
        for (i, s) in self.0.iter().enumerate() {
            m[i][s.axis as usize] = if s.negative { -1 } else { 1 };
        }
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    }

    /// A sensor-frame vector expressed in the head frame.
    #[inline]
    pub fn apply(&self, v: [f32; 3]) -> [f32; 3] {
        [self.0[0].pick(v), self.0[1].pick(v), self.0[2].pick(v)]
    }
}

impl fmt::Display for AxisRemap {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{},{},{}", self.0[0], self.0[1], self.0[2])
    }
}

/// An order of the three axes without signs, e.g. `y,x,z` (ActiLife's Axis1 = Y,
/// Axis2 = X, Axis3 = Z): output axis `k` is input axis `self.0[k]` (0 = x, 1 = y,
/// 2 = z). Unlike [`AxisRemap`] it may be a mirror permutation: it names columns, it
/// does not rotate a sensor.
///
/// # Examples
///
/// ```
/// use vestib_firmware::frame::AxisOrder;
/// let order: AxisOrder = "y,x,z".parse().unwrap();
/// assert_eq!(order, AxisOrder::ACTILIFE);
/// assert_eq!(order.apply([1.0, 2.0, 3.0]), [2.0, 1.0, 3.0]);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AxisOrder(pub [usize; 3]);

impl AxisOrder {
    /// x, y, z as they are.
    pub const XYZ: Self = Self([0, 1, 2]);
    /// ActiLife's Axis1, Axis2, Axis3 = Y, X, Z (ActiGraph GT3X File Format, `log.bin`
    /// activity records; REFERENCE.md section 9).
    pub const ACTILIFE: Self = Self([1, 0, 2]);

    /// The values of `v` (x, y, z) in this order.
    pub fn apply<T: Copy>(self, v: [T; 3]) -> [T; 3] {
        [v[self.0[0]], v[self.0[1]], v[self.0[2]]]
    }

    /// The names of the output axes in this order.
    pub fn names(self) -> [&'static str; 3] {
        self.0.map(|i| AXIS_NAMES[i])
    }
}

/// Why an axis order string was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AxisOrderError {
    /// Not exactly three comma-separated entries.
    Count,
    /// Entry `position` (0-based) is not x, y or z.
    BadAxis {
        /// Index of the entry, from 0.
        position: usize,
    },
    /// An axis appears twice.
    Repeated,
}

impl fmt::Display for AxisOrderError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Count => write!(f, "give three axes, e.g. y,x,z"),
            Self::BadAxis { position } => write!(
                f,
                "entry {} is not x, y or z (example: y,x,z)",
                position + 1
            ),
            Self::Repeated => write!(f, "each of x, y, z must appear once"),
        }
    }
}

impl core::error::Error for AxisOrderError {}

impl FromStr for AxisOrder {
    type Err = AxisOrderError;
    /// `y,x,z`: each of x, y, z once, case-insensitive.
    fn from_str(s: &str) -> Result<Self, AxisOrderError> {
        let mut order = [0usize; 3];
        let mut n = 0;
        for (i, part) in s.split(',').enumerate() {
            if i >= 3 {
                return Err(AxisOrderError::Count);
            }
            order[i] = axis_index(part).ok_or(AxisOrderError::BadAxis { position: i })?;
            n += 1;
        }
        if n != 3 {
            return Err(AxisOrderError::Count);
        }
        if order[0] == order[1] || order[1] == order[2] || order[0] == order[2] {
            return Err(AxisOrderError::Repeated);
        }
        Ok(Self(order))
    }
}

impl fmt::Display for AxisOrder {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [a, b, c] = self.names();
        write!(f, "{a},{b},{c}")
    }
}

/// Why an axis remap string was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RemapError {
    /// Not exactly three comma-separated entries.
    Count,
    /// Entry `position` (0-based) is not one of `+x -x +y -y +z -z`.
    BadAxis {
        /// Index of the entry, from 0.
        position: usize,
    },
    /// A sensor axis appears twice.
    RepeatedAxis {
        /// The repeated sensor axis: 0 = x, 1 = y, 2 = z.
        axis: u8,
    },
    /// The mapping is a reflection (determinant -1), which no physical mount produces.
    Mirrored,
}

impl fmt::Display for RemapError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Count => write!(f, "expected three signed axes such as `+x,-z,+y`"),
            Self::BadAxis { position } => write!(
                f,
                "entry {} is not one of +x, -x, +y, -y, +z, -z (example: `+x,-z,+y`)",
                position + 1
            ),
            Self::RepeatedAxis { axis } => write!(
                f,
                "sensor axis {} is used twice; each of x, y, z must appear once",
                AXIS_NAMES[*axis as usize]
            ),
            Self::Mirrored => write!(
                f,
                "this mapping is a mirror image (determinant -1); flip the sign of one axis"
            ),
        }
    }
}

impl core::error::Error for RemapError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_orders() {
        assert_eq!("y,x,z".parse(), Ok(AxisOrder([1, 0, 2])));
        assert_eq!("Y, X, Z".parse::<AxisOrder>(), Ok(AxisOrder::ACTILIFE));
        assert_eq!("x,x,z".parse::<AxisOrder>(), Err(AxisOrderError::Repeated));
        assert_eq!("x,y".parse::<AxisOrder>(), Err(AxisOrderError::Count));
        assert_eq!(
            "x,y,w".parse::<AxisOrder>(),
            Err(AxisOrderError::BadAxis { position: 2 })
        );
        let mut text = heapless::String::<8>::new();
        core::fmt::write(&mut text, format_args!("{}", AxisOrder::ACTILIFE)).unwrap();
        assert_eq!(text.as_str(), "y,x,z");
        assert_eq!(axis_index(" Z "), Some(2));
        assert_eq!(axis_index("w"), None);
    }

    #[test]
    fn parse_and_apply() {
        let r = AxisRemap::parse("+x,-z,+y").unwrap();
        assert_eq!(r.apply([1.0, 2.0, 3.0]), [1.0, -3.0, 2.0]);
        let mut s = heapless::String::<16>::new();
        core::fmt::write(&mut s, format_args!("{r}")).unwrap();
        assert_eq!(s.as_str(), "+x,-z,+y");
        assert_eq!(AxisRemap::parse("x, y ,Z").unwrap(), AxisRemap::IDENTITY);
    }

    #[test]
    fn rejects_bad_remaps() {
        assert_eq!(AxisRemap::parse("+x,+y"), Err(RemapError::Count));
        assert_eq!(AxisRemap::parse("+x,+y,+z,+x"), Err(RemapError::Count));
        assert_eq!(
            AxisRemap::parse("+x,+q,+z"),
            Err(RemapError::BadAxis { position: 1 })
        );
        assert_eq!(
            AxisRemap::parse("+x,+x,+z"),
            Err(RemapError::RepeatedAxis { axis: 0 })
        );
        assert_eq!(AxisRemap::parse("+x,+y,-z"), Err(RemapError::Mirrored));
        assert!(AxisRemap::parse("+y,+x,-z").is_ok());
    }
}
