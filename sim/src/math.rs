//! The simulator's 3-D math vocabulary, in the pattern of rapier's `math` module: one
//! scalar type and nalgebra aliases for vectors, matrices, rotations and quaternions,
//! plus the few rotation helpers nalgebra lacks or computes less accurately.
//!
//! Conventions (those of `vestib-firmware`): head frame x nasal, y left, z up (Reid's
//! frame); earth frame NWU (z up); an orientation rotates head-frame vectors into the
//! earth frame, so `r * v_head = v_earth` and `r.inverse() * v_earth = v_head`.
//!
//! Why these helpers and not nalgebra's: `Rotation3::scaled_axis`, `angle` and
//! `angle_to` go through `acos` of the trace or of the quaternion's scalar part, which
//! loses half the digits near 0 (an angle of 1e-8 rad reads as 0) and near pi; the
//! simulator's keyframes and sampled motions need the rotation vector to roundoff, so
//! `log_map` uses `atan2` on the quaternion. `rotation_zyx` only names the project's Euler
//! convention (nalgebra's `from_euler_angles` takes roll, pitch, yaw in that order).
//!
//! The SPH solver and the Voronoi cells are generic over the dimension and keep plain
//! arrays (see their module docs); the modal solvers' sparse vectors are n-vectors,
//! not 3-D kinematics.

/// The simulator's scalar: f64 everywhere.
pub(crate) type Real = f64;
/// A 3-vector: positions (m), velocities, forces, rotation vectors (rad).
pub type Vector = nalgebra::Vector3<Real>;
/// A general 3x3 matrix (not necessarily a rotation).
pub(crate) type Matrix = nalgebra::Matrix3<Real>;
/// A rotation (orientation head -> earth unless said otherwise).
pub type Rotation = nalgebra::Rotation3<Real>;
/// A unit quaternion, head -> earth like the rotations.
pub type UnitQuat = nalgebra::UnitQuaternion<Real>;
/// A quaternion, not necessarily of unit norm.
pub(crate) type Quaternion = nalgebra::Quaternion<Real>;

/// `R = Rz(yaw) Ry(pitch) Rx(roll)` (intrinsic Z-Y'-X''), angles in rad. Positive pitch
/// is nose down, positive roll right ear down, positive yaw to the left (right-hand
/// rule about +z up).
pub(crate) fn rotation_zyx(yaw_rad: Real, pitch_rad: Real, roll_rad: Real) -> Rotation {
    Rotation::from_euler_angles(roll_rad, pitch_rad, yaw_rad)
}

/// Rotation about +x by `deg` degrees (positive: right ear down, for the head).
pub(crate) fn rot_x_deg(deg: Real) -> Rotation {
    rotation_zyx(0.0, 0.0, deg.to_radians())
}

/// Rotation about +y by `deg` degrees (positive: nose down, for the head).
pub fn rot_y_deg(deg: Real) -> Rotation {
    rotation_zyx(0.0, deg.to_radians(), 0.0)
}

/// Rotation about +z by `deg` degrees (positive: nose to the left, for the head).
pub fn rot_z_deg(deg: Real) -> Rotation {
    rotation_zyx(deg.to_radians(), 0.0, 0.0)
}

/// The unit quaternion of `[w, x, y, z]` (scalar first, normalised).
pub fn quat_wxyz(w: Real, x: Real, y: Real, z: Real) -> UnitQuat {
    UnitQuat::from_quaternion(Quaternion::new(w, x, y, z))
}

/// The exponential map: rotation by `|phi|` rad about `phi / |phi|` (Rodrigues); the
/// series form below 1e-8 rad keeps it accurate near zero.
pub fn exp_map(phi: &Vector) -> Rotation {
    let th2 = phi.norm_squared();
    let th = th2.sqrt();
    let (a, b) = if th < 1e-8 {
        (1.0 - th2 / 6.0, 0.5 - th2 / 24.0)
    } else {
        (th.sin() / th, (1.0 - th.cos()) / th2)
    };
    let (x, y, z) = (phi.x, phi.y, phi.z);
    // R = I + a [phi]x + b [phi]x^2, [phi]x^2 = phi phi^T - th^2 I.
    Rotation::from_matrix_unchecked(Matrix::new(
        1.0 + b * (x * x - th2),
        -a * z + b * x * y,
        a * y + b * x * z,
        a * z + b * x * y,
        1.0 + b * (y * y - th2),
        -a * x + b * y * z,
        -a * y + b * x * z,
        a * x + b * y * z,
        1.0 + b * (z * z - th2),
    ))
}

/// The unit quaternion of a rotation (Shepperd's method, nalgebra's), in the
/// hemisphere `w >= 0`.
pub fn quat_from_rotation(r: &Rotation) -> UnitQuat {
    let q = UnitQuat::from_rotation_matrix(r);
    if q.w < 0.0 {
        UnitQuat::new_unchecked(-q.into_inner())
    } else {
        q
    }
}

/// The quaternion's coefficients `[w, x, y, z]` (scalar first, as in the firmware and
/// the recordings' files).
pub fn wxyz(q: &UnitQuat) -> [Real; 4] {
    [q.w, q.i, q.j, q.k]
}

/// The logarithm map: the rotation vector (axis * angle, angle in [0, pi], rad) of `r`,
/// through its quaternion with `atan2` (accurate near 0 and near pi, where the trace
/// form is not).
pub(crate) fn log_map(r: &Rotation) -> Vector {
    let q = quat_from_rotation(r);
    let v = q.vector();
    let s = v.norm();
    if s < 1e-300 {
        return Vector::zeros();
    }
    v * (2.0 * s.atan2(q.w) / s)
}

/// Angle of the rotation taking `a` to `b`, rad, in [0, pi].
pub fn angle_between(a: &Rotation, b: &Rotation) -> Real {
    log_map(&(a.inverse() * b)).norm()
}

/// Spherical linear interpolation from `a` (s = 0) to `b` (s = 1) along the shorter
/// arc: `a exp(s log(a^T b))`.
pub fn slerp(a: &Rotation, b: &Rotation, s: Real) -> Rotation {
    a * exp_map(&(log_map(&(a.inverse() * b)) * s))
}

/// Largest deviation of `m^T m` from the identity and of `det m` from 1; below ~1e-9
/// for any rotation built in f64.
pub(crate) fn orthonormality_error(m: &Matrix) -> Real {
    let e = (m.transpose() * m - Matrix::identity()).abs().max();
    e.max((m.determinant() - 1.0).abs())
}

/// Serde adapters: scene files give vectors as TOML arrays `[x, y, z]`, read as arrays
/// (the same messages for a wrong length or type) and converted.
pub(crate) mod toml_array {
    use super::{Real, Vector};
    use serde::{Deserialize, Deserializer};

    /// An optional vector `[x, y, z]` (with `#[serde(default)]` for a missing key).
    pub(crate) fn option_vector<'de, D: Deserializer<'de>>(
        d: D,
    ) -> Result<Option<Vector>, D::Error> {
        Option::<[Real; 3]>::deserialize(d).map(|v| v.map(Vector::from))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quaternion_of_rotation_round_trips() {
        let m = rotation_zyx(0.3, -0.4, 1.1);
        let m2 = UnitQuat::from_rotation_matrix(&m).to_rotation_matrix();
        assert!((m.matrix() - m2.matrix()).abs().max() < 1e-12);
    }

    #[test]
    fn euler_convention_is_yaw_pitch_roll() {
        // Pitch nose down turns the nose (+x) toward -z; roll right ear down turns the
        // left ear (+y) up.
        let nose = rot_y_deg(90.0) * Vector::x();
        assert!((nose - Vector::new(0.0, 0.0, -1.0)).norm() < 1e-15);
        let left = rot_x_deg(90.0) * Vector::y();
        assert!((left - Vector::z()).norm() < 1e-15);
        let r = rotation_zyx(0.4, -0.3, 0.8);
        let composed = rot_z_deg(0.4f64.to_degrees())
            * rot_y_deg((-0.3f64).to_degrees())
            * rot_x_deg(0.8f64.to_degrees());
        assert!((r.matrix() - composed.matrix()).abs().max() < 1e-15);
    }

    #[test]
    fn exp_and_log_are_inverse_up_to_pi() {
        for phi in [
            [0.0, 0.0, 0.0],
            [1e-10, -2e-10, 3e-10],
            [0.3, -0.2, 0.9],
            [0.0, 3.1, 0.0],
            [core::f64::consts::PI - 1e-5, 0.0, 0.0],
        ] {
            let phi = Vector::from(phi);
            let back = log_map(&exp_map(&phi));
            assert!((back - phi).abs().max() < 1e-9, "{phi:?} -> {back:?}");
            assert!(orthonormality_error(exp_map(&phi).matrix()) < 1e-12);
        }
        // Rodrigues against the Euler construction: 90 deg about z is yaw 90.
        let m = exp_map(&Vector::new(0.0, 0.0, core::f64::consts::FRAC_PI_2));
        assert!((m.matrix() - rot_z_deg(90.0).matrix()).abs().max() < 1e-12);
    }

    #[test]
    fn slerp_halfway_is_half_the_angle() {
        let a = rotation_zyx(0.2, 0.1, -0.3);
        let b = rotation_zyx(-1.0, 0.7, 0.4);
        let total = angle_between(&a, &b);
        let mid = slerp(&a, &b, 0.5);
        assert!((angle_between(&a, &mid) - 0.5 * total).abs() < 1e-12);
        assert!((angle_between(&mid, &b) - 0.5 * total).abs() < 1e-12);
    }
}
