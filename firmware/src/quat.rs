//! Unit quaternions for orientation.
//!
//! Hamilton convention, scalar first: `q = w + xi + yj + zk`. A [`Quat`] used as an
//! orientation rotates head-frame vectors into the earth frame: `v_earth = q v_head q*`.
//! Every operation that produces an orientation renormalises, and a degenerate input
//! (zero or non-finite) gives the identity rather than NaN.

use crate::math::{cos, cross, dot, normalize, sin, sqrt, Vec3};

/// A quaternion `w + xi + yj + zk`. The rotation by `angle` about the unit vector `axis`
/// is the unit quaternion `(cos(angle/2), axis sin(angle/2))`; as an orientation it
/// rotates head-frame vectors into the earth frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quat {
    /// Scalar part.
    pub w: f32,
    /// Vector part along x (i).
    pub x: f32,
    /// Vector part along y (j).
    pub y: f32,
    /// Vector part along z (k).
    pub z: f32,
}

impl Default for Quat {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl core::ops::Mul for Quat {
    type Output = Quat;
    fn mul(self, r: Quat) -> Quat {
        self.hamilton(r)
    }
}

impl Quat {
    /// No rotation: `1 + 0i + 0j + 0k`.
    pub const IDENTITY: Self = Self {
        w: 1.0,
        x: 0.0,
        y: 0.0,
        z: 0.0,
    };

    /// `w + xi + yj + zk`, as given (not normalised).
    pub const fn new(w: f32, x: f32, y: f32, z: f32) -> Self {
        Self { w, x, y, z }
    }

    /// The conjugate `w - xi - yj - zk`: for a unit quaternion, the inverse rotation.
    pub fn conj(self) -> Self {
        Self::new(self.w, -self.x, -self.y, -self.z)
    }

    /// Hamilton product `self * r` (also available as the `*` operator).
    pub fn hamilton(self, r: Self) -> Self {
        let (a, b) = (self, r);
        Self::new(
            a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
            a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
            a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
            a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w,
        )
    }

    /// `sqrt(w^2 + x^2 + y^2 + z^2)`; 1 for a rotation.
    pub fn norm(self) -> f32 {
        sqrt(self.w * self.w + self.x * self.x + self.y * self.y + self.z * self.z)
    }

    /// Unit quaternion with the same direction, with `w >= 0` (the two signs describe
    /// the same rotation). Zero or non-finite input gives the identity.
    pub fn normalized(self) -> Self {
        let n = self.norm();
        if !(n.is_finite() && n > 1e-20) {
            return Self::IDENTITY;
        }
        let k = if self.w < 0.0 { -1.0 / n } else { 1.0 / n };
        Self::new(self.w * k, self.x * k, self.y * k, self.z * k)
    }

    /// Rotation by `angle_rad` about the unit vector `axis`.
    pub fn from_axis_angle(axis: Vec3, angle_rad: f32) -> Self {
        let h = 0.5 * angle_rad;
        let s = sin(h);
        Self::new(cos(h), axis[0] * s, axis[1] * s, axis[2] * s).normalized()
    }

    /// The exponential map of a rotation vector `r` (axis times angle, rad): exact for
    /// any angle, with the small-angle series near zero so tiny steps keep full accuracy.
    pub fn from_rotation_vector(r: Vec3) -> Self {
        let theta2 = dot(r, r);
        let theta = sqrt(theta2);
        let (c, k) = if theta < 1e-4 {
            // cos(t/2) ~ 1 - t^2/8, sin(t/2)/t ~ 1/2 - t^2/48.
            (1.0 - theta2 / 8.0, 0.5 - theta2 / 48.0)
        } else {
            (cos(0.5 * theta), sin(0.5 * theta) / theta)
        };
        Self::new(c, r[0] * k, r[1] * k, r[2] * k).normalized()
    }

    /// The shortest rotation that takes unit vector `from` onto unit vector `to`.
    pub fn from_two_vectors(from: Vec3, to: Vec3) -> Self {
        let d = dot(from, to);
        if d < -0.999_999 {
            // Opposite vectors: any axis perpendicular to `from` works.
            let trial = if from[0].abs() < 0.9 {
                [1.0, 0.0, 0.0]
            } else {
                [0.0, 1.0, 0.0]
            };
            let axis = normalize(cross(from, trial)).unwrap_or([0.0, 0.0, 1.0]);
            return Self::new(0.0, axis[0], axis[1], axis[2]);
        }
        let c = cross(from, to);
        Self::new(1.0 + d, c[0], c[1], c[2]).normalized()
    }

    /// Rotates `v` by this quaternion: `q v q*`.
    pub fn rotate(self, v: Vec3) -> Vec3 {
        // v' = v + 2w (u x v) + 2 u x (u x v), with u the vector part.
        let u = [self.x, self.y, self.z];
        let t = cross(u, v);
        let t2 = [2.0 * t[0], 2.0 * t[1], 2.0 * t[2]];
        let ut = cross(u, t2);
        [
            v[0] + self.w * t2[0] + ut[0],
            v[1] + self.w * t2[1] + ut[1],
            v[2] + self.w * t2[2] + ut[2],
        ]
    }

    /// The earth's up direction (+z of the earth frame) seen in the head frame, for an
    /// orientation that rotates head into earth: the third row of R(q).
    pub fn up_in_body(self) -> Vec3 {
        let Self { w, x, y, z } = self;
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::angle_between;

    #[test]
    fn rotation_vector_matches_axis_angle() {
        let q1 = Quat::from_rotation_vector([0.0, 0.0, 1.0]);
        let q2 = Quat::from_axis_angle([0.0, 0.0, 1.0], 1.0);
        assert!((q1.w - q2.w).abs() < 1e-6 && (q1.z - q2.z).abs() < 1e-6);
        let v = q1.rotate([1.0, 0.0, 0.0]);
        assert!((v[0] - 1f32.cos()).abs() < 1e-6 && (v[1] - 1f32.sin()).abs() < 1e-6);
    }

    #[test]
    fn up_in_body_is_inverse_rotation_of_z() {
        let q = Quat::from_axis_angle([0.6, 0.0, 0.8], 0.7);
        let up = q.up_in_body();
        let back = q.conj().rotate([0.0, 0.0, 1.0]);
        for i in 0..3 {
            assert!((up[i] - back[i]).abs() < 1e-6);
        }
        // Pitch nose-down by 30 deg (about +y): the forward axis tilts down, so "up"
        // seen from the head leans backwards (-x).
        let q = Quat::from_axis_angle([0.0, 1.0, 0.0], 30f32.to_radians());
        let up = q.up_in_body();
        assert!((up[0] + 0.5).abs() < 1e-6 && (up[2] - 0.75f32.sqrt()).abs() < 1e-6);
    }

    #[test]
    fn two_vectors_including_opposite() {
        let a = [0.0, 0.0, 1.0];
        for b in [[1.0, 0.0, 0.0], [0.0, 0.6, -0.8], [0.0, 0.0, -1.0]] {
            let q = Quat::from_two_vectors(a, b);
            assert!(angle_between(q.rotate(a), b) < 1e-3, "{b:?}");
        }
    }

    #[test]
    fn degenerate_normalize_is_identity() {
        assert_eq!(Quat::new(0.0, 0.0, 0.0, 0.0).normalized(), Quat::IDENTITY);
        assert_eq!(
            Quat::new(f32::NAN, 0.0, 0.0, 0.0).normalized(),
            Quat::IDENTITY
        );
    }
}
