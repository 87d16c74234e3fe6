//! Scalar math for the firmware stages.
//!
//! `core` has no `sqrt`, `sin` or `atan2` on stable Rust, so a `no_std` crate must bring
//! its own. The default is [`libm`] (a port of musl's libm: correctly rounded or within
//! 1 ulp for these functions), because the estimators' error budget is 0.1 deg.
//! micromath's approximations (`sqrt` within ~5 %, `sin`/`atan2` within ~0.002 rad =
//! 0.11 deg, per its own docs) are available behind the `fast-math` feature for cores
//! without an FPU where code size matters more than accuracy; the accuracy tests of this
//! crate do not hold with that feature on.
//!
//! Trigonometric inverses clamp their argument to [-1, 1] so that rounding never turns a
//! unit-vector dot product of 1.0000001 into NaN.

#[cfg(not(feature = "fast-math"))]
mod imp {
    #[inline]
    pub fn sqrt(x: f32) -> f32 {
        libm::sqrtf(x)
    }
    #[inline]
    pub fn sin(x: f32) -> f32 {
        libm::sinf(x)
    }
    #[inline]
    pub fn cos(x: f32) -> f32 {
        libm::cosf(x)
    }
    #[inline]
    pub fn atan2(y: f32, x: f32) -> f32 {
        libm::atan2f(y, x)
    }
    #[inline]
    pub fn asin_unclamped(x: f32) -> f32 {
        libm::asinf(x)
    }
    #[inline]
    pub fn acos_unclamped(x: f32) -> f32 {
        libm::acosf(x)
    }
    #[inline]
    pub fn tan(x: f32) -> f32 {
        libm::tanf(x)
    }
}

#[cfg(feature = "fast-math")]
mod imp {
    use micromath::F32Ext;
    #[inline]
    pub fn sqrt(x: f32) -> f32 {
        F32Ext::sqrt(x)
    }
    #[inline]
    pub fn sin(x: f32) -> f32 {
        F32Ext::sin(x)
    }
    #[inline]
    pub fn cos(x: f32) -> f32 {
        F32Ext::cos(x)
    }
    #[inline]
    pub fn atan2(y: f32, x: f32) -> f32 {
        F32Ext::atan2(y, x)
    }
    #[inline]
    pub fn asin_unclamped(x: f32) -> f32 {
        F32Ext::asin(x)
    }
    #[inline]
    pub fn acos_unclamped(x: f32) -> f32 {
        F32Ext::acos(x)
    }
    #[inline]
    pub fn tan(x: f32) -> f32 {
        F32Ext::tan(x)
    }
}

/// Square root of `x >= 0`.
#[inline]
pub fn sqrt(x: f32) -> f32 {
    imp::sqrt(x)
}

/// Sine of an angle in rad.
#[inline]
pub fn sin(x: f32) -> f32 {
    imp::sin(x)
}

/// Cosine of an angle in rad.
#[inline]
pub fn cos(x: f32) -> f32 {
    imp::cos(x)
}

/// Tangent of an angle in rad.
#[inline]
pub fn tan(x: f32) -> f32 {
    imp::tan(x)
}

/// Angle of the point `(x, y)` from the +x axis, rad, in [-pi, pi].
#[inline]
pub fn atan2(y: f32, x: f32) -> f32 {
    imp::atan2(y, x)
}

/// `asin` with its argument clamped to [-1, 1] (NaN stays NaN).
#[inline]
pub fn asin(x: f32) -> f32 {
    imp::asin_unclamped(x.clamp(-1.0, 1.0))
}

/// `acos` with its argument clamped to [-1, 1] (NaN stays NaN).
#[inline]
pub fn acos(x: f32) -> f32 {
    imp::acos_unclamped(x.clamp(-1.0, 1.0))
}

/// A 3-vector in whatever frame and unit the caller states.
pub type Vec3 = [f32; 3];

#[inline]
pub(crate) fn dot(a: Vec3, b: Vec3) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline]
pub(crate) fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline]
pub(crate) fn norm(a: Vec3) -> f32 {
    sqrt(dot(a, a))
}

#[inline]
pub(crate) fn scale(a: Vec3, k: f32) -> Vec3 {
    [a[0] * k, a[1] * k, a[2] * k]
}

#[inline]
pub(crate) fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

#[inline]
pub(crate) fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline]
pub(crate) fn is_finite3(a: Vec3) -> bool {
    a[0].is_finite() && a[1].is_finite() && a[2].is_finite()
}

/// Unit vector along `a`, or `None` when `a` is zero, tiny or not finite.
#[inline]
pub(crate) fn normalize(a: Vec3) -> Option<Vec3> {
    let n = norm(a);
    if n.is_finite() && n > 1e-12 {
        Some(scale(a, 1.0 / n))
    } else {
        None
    }
}

/// Angle between two vectors in radians, in [0, pi]; robust near 0 and pi because it
/// uses atan2(|a x b|, a . b) rather than acos of the dot product.
#[inline]
pub fn angle_between(a: Vec3, b: Vec3) -> f32 {
    atan2(norm(cross(a, b)), dot(a, b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_trig_clamps_rounding_overshoot() {
        assert_eq!(asin(1.000_000_1), core::f32::consts::FRAC_PI_2);
        assert!((acos(-1.000_001) - core::f32::consts::PI).abs() < 1e-6);
        assert!(asin(f32::NAN).is_nan());
    }

    #[test]
    fn angle_between_is_accurate_for_tiny_angles() {
        let a = [1.0, 0.0, 0.0];
        let b = [1.0, 1e-5, 0.0];
        // acos(dot) would give 0 in f32 here; atan2 resolves 1e-5 rad.
        let got = angle_between(a, b);
        assert!((got - 1e-5).abs() < 1e-9, "{got}");
    }

    #[test]
    fn normalize_rejects_zero_and_nan() {
        assert!(normalize([0.0; 3]).is_none());
        assert!(normalize([f32::NAN, 1.0, 0.0]).is_none());
        let u = normalize([3.0, 0.0, 4.0]).unwrap();
        assert!((norm(u) - 1.0).abs() < 1e-7);
    }
}
