//! The handful of scalar functions the kinematics needs, behind one door.
//!
//! With the `std` feature the platform's `f32` methods are used (LLVM turns `sqrt` into one
//! instruction and can vectorise it); without it, the pure-Rust `libm` crate. `atan2` is our own
//! branch-free polynomial (see [`atan2`]) so that the hot paths vectorise and cost the same on every
//! target.

#[cfg(feature = "std")]
mod backend {
    /// Square root.
    #[inline(always)]
    pub fn sqrt(x: f32) -> f32 {
        x.sqrt()
    }
    /// `(sin x, cos x)`.
    #[inline(always)]
    pub fn sin_cos(x: f32) -> (f32, f32) {
        x.sin_cos()
    }
    /// `√(x² + y²)` without overflow.
    #[inline(always)]
    pub fn hypot(x: f32, y: f32) -> f32 {
        x.hypot(y)
    }
}

#[cfg(all(not(feature = "std"), feature = "libm"))]
mod backend {
    /// Square root.
    #[inline(always)]
    pub fn sqrt(x: f32) -> f32 {
        libm::sqrtf(x)
    }
    /// `(sin x, cos x)`.
    #[inline(always)]
    pub fn sin_cos(x: f32) -> (f32, f32) {
        libm::sincosf(x)
    }
    /// `√(x² + y²)` without overflow.
    #[inline(always)]
    pub fn hypot(x: f32, y: f32) -> f32 {
        libm::hypotf(x, y)
    }
}

pub use backend::{hypot, sin_cos, sqrt};

/// π as `f32`.
pub const PI: f32 = core::f32::consts::PI;
/// π/2 as `f32`.
pub const FRAC_PI_2: f32 = core::f32::consts::FRAC_PI_2;

/// Odd minimax-style polynomial for `atan(t)` on `t ∈ [0, 1]`: `t·(c0 + c1·t² + … + c7·t¹⁴)`.
///
/// Fitted for this crate by iteratively re-weighted least squares on Chebyshev nodes; evaluated in
/// `f32` with Horner's rule its largest error over `[0, 1]` is 1.1e-7 rad (about one ulp of π/4),
/// measured on 200 001 evenly spaced points against a double-precision `atan`.
const ATAN_COEFFS: [f32; 8] = [
    0.999_999_34,
    -0.333_298_62,
    0.199_465_66,
    -0.139_086_28,
    0.096_421_9,
    -0.055_912_18,
    0.021_862_838,
    -0.004_054_53,
];

/// `atan2(y, x)` in radians, in `[-π, π]`, without branches (so loops over it vectorise).
///
/// Quadrant reduction: `t = min(|x|,|y|) / max(|x|,|y|)` lies in `[0, 1]`; the result is mirrored
/// by `π/2 − a` when `|y| > |x|`, by `π − a` when `x < 0`, and takes the sign of `y`.
/// `atan2(0, 0)` is `0` (as in C's `atan2` for `+0`); NaN in gives NaN out.
#[inline(always)]
#[must_use]
pub fn atan2(y: f32, x: f32) -> f32 {
    let ax = x.abs();
    let ay = y.abs();
    let hi = ax.max(ay);
    let lo = ax.min(ay);
    // `hi == 0` only for (0, 0): divide by 1 instead so `t = 0`.
    let t = lo / if hi > 0.0 { hi } else { 1.0 };
    let s = t * t;
    let c = &ATAN_COEFFS;
    let p = c[7];
    let p = p * s + c[6];
    let p = p * s + c[5];
    let p = p * s + c[4];
    let p = p * s + c[3];
    let p = p * s + c[2];
    let p = p * s + c[1];
    let p = p * s + c[0];
    let mut a = p * t;
    if ay > ax {
        a = FRAC_PI_2 - a;
    }
    if x < 0.0 {
        a = PI - a;
    }
    // `min`/`max` drop a NaN operand, so restore it explicitly.
    if x.is_nan() || y.is_nan() {
        a = f32::NAN;
    }
    a.copysign(y)
}

/// `acos(c)` for `c ∈ [-1, 1]` (callers clamp first), via `atan2(√(1−c²), c)`.
#[inline(always)]
#[must_use]
pub fn acos(c: f32) -> f32 {
    atan2(sqrt((1.0 - c) * (1.0 + c)), c)
}

/// Wraps an angle to `(-π, π]`.
#[inline]
#[must_use]
pub fn wrap_angle(a: f32) -> f32 {
    // Two conditional steps suffice for inputs within (-3π, 3π], which is every sum this crate forms.
    let mut a = a;
    if a > PI {
        a -= 2.0 * PI;
    }
    if a <= -PI {
        a += 2.0 * PI;
    }
    if a > PI {
        a -= 2.0 * PI;
    }
    if a <= -PI {
        a += 2.0 * PI;
    }
    a
}

/// Degrees to radians.
#[inline]
#[must_use]
pub fn deg(d: f32) -> f32 {
    d * (PI / 180.0)
}

/// Radians to degrees.
#[inline]
#[must_use]
pub fn to_deg(r: f32) -> f32 {
    r * (180.0 / PI)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atan2_matches_std_everywhere() {
        let mut worst = 0.0f64;
        for i in 0..=720 {
            for r in [1e-3f32, 0.5, 1.0, 37.0, 1e6] {
                let a = (i as f32) * (PI / 360.0) - PI;
                let (y, x) = ((a.sin() * r), (a.cos() * r));
                let got = atan2(y, x) as f64;
                let want = (y as f64).atan2(x as f64);
                let mut d = (got - want).abs();
                if d > core::f64::consts::PI {
                    d = 2.0 * core::f64::consts::PI - d;
                }
                worst = worst.max(d);
            }
        }
        assert!(worst < 3e-7, "worst atan2 error {worst}");
    }

    #[test]
    fn atan2_edge_cases() {
        assert_eq!(atan2(0.0, 0.0), 0.0);
        assert!(atan2(f32::NAN, 1.0).is_nan());
        assert!(atan2(1.0, f32::NAN).is_nan());
        assert!((atan2(1.0, 0.0) - FRAC_PI_2).abs() < 1e-7);
        assert!((atan2(0.0, -1.0) - PI).abs() < 1e-7);
        assert!((atan2(-1.0, 0.0) + FRAC_PI_2).abs() < 1e-7);
    }

    #[test]
    fn acos_matches_std() {
        for i in 0..=2000 {
            let c = -1.0 + i as f32 / 1000.0;
            let got = acos(c) as f64;
            let want = (c as f64).acos();
            assert!((got - want).abs() < 4e-7, "acos({c}) = {got}, want {want}");
        }
    }

    #[test]
    fn wrap_angle_range() {
        for i in -300..=300 {
            let a = i as f32 * 0.03;
            let w = wrap_angle(a);
            assert!(w > -PI - 1e-6 && w <= PI + 1e-6, "{a} -> {w}");
            let d = (w - a) / (2.0 * PI);
            assert!((d - d.round()).abs() < 1e-4);
        }
    }
}
