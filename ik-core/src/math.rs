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
    /// `(sin x, cos x)` of the platform, for arguments too large for [`super::sin_cos`]'s reduction.
    #[inline(always)]
    pub fn sin_cos_wide(x: f32) -> (f32, f32) {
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
    /// `(sin x, cos x)` from libm, for arguments too large for [`super::sin_cos`]'s reduction.
    #[inline(always)]
    pub fn sin_cos_wide(x: f32) -> (f32, f32) {
        libm::sincosf(x)
    }
    /// `√(x² + y²)` without overflow.
    #[inline(always)]
    pub fn hypot(x: f32, y: f32) -> f32 {
        libm::hypotf(x, y)
    }
}

use backend::sin_cos_wide;
pub use backend::{hypot, sqrt};

pub(crate) mod lanes;

/// `√(a² + b²)`: the plain formula (fast, vectorisable, identical in the batch kernel) when the
/// squares cannot overflow, `hypot` otherwise.
#[inline(always)]
#[must_use]
pub fn norm2(a: f32, b: f32) -> f32 {
    if a.abs() < 1e18 && b.abs() < 1e18 {
        sqrt(a * a + b * b)
    } else {
        hypot(a, b)
    }
}

/// π as `f32`.
pub const PI: f32 = core::f32::consts::PI;
/// π/2 as `f32`.
pub const FRAC_PI_2: f32 = core::f32::consts::FRAC_PI_2;

/// Odd minimax-style polynomial for `atan(t)` on `t ∈ [0, 1]`: `t·(c0 + c1·t² + … + c7·t¹⁴)`.
///
/// Fitted for this crate by iteratively re-weighted least squares on Chebyshev nodes; evaluated in
/// `f32` with Horner's rule its largest error over `[0, 1]` is 1.1e-7 rad (about one ulp of π/4),
/// measured on 200 001 evenly spaced points against a double-precision `atan`.
pub(crate) const ATAN_COEFFS: [f32; 8] = [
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
    // Plain selects rather than `f32::max`/`min`: those must drop a NaN operand, which costs a
    // dozen instructions per call on x86 (callgrind, issue 17); here a NaN is restored below
    // whatever the selects give, so the results are the same bits for every input.
    let y_larger = ay > ax;
    let hi = if y_larger { ay } else { ax };
    let lo = if y_larger { ax } else { ay };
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
    if y_larger {
        a = FRAC_PI_2 - a;
    }
    if x < 0.0 {
        a = PI - a;
    }
    // A NaN operand may have been dropped by the selects above, so restore it explicitly.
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

/// Below this magnitude (rad) [`sin_cos`] reduces the argument itself; above, the platform's does.
const SIN_COS_REDUCTION_LIMIT: f32 = 1.0e3;

/// `(sin x, cos x)`: reduced to `r ∈ [−π/4, π/4]` by a two-part π/2 (Cody–Waite), then the Taylor
/// series to x⁹ (sine) and x⁸ (cosine), whose truncation error there is below 3e-8. Same results
/// on every target, and no calls, so loops over it vectorise.
#[inline(always)]
#[must_use]
pub fn sin_cos(x: f32) -> (f32, f32) {
    if x.abs() > SIN_COS_REDUCTION_LIMIT || x.is_nan() {
        return sin_cos_wide(x);
    }
    // π/2 split so that k·PIO2_HI is exact for |k| < 2¹² (its last 12 mantissa bits are zero).
    const PIO2_HI: f32 = 1.570_312_5;
    const PIO2_LO: f32 = 4.838_268e-4;
    // The magic sum's low mantissa bits hold k itself, so the quadrant needs no conversion.
    let m = x * core::f32::consts::FRAC_2_PI + ROUNDING_MAGIC;
    let quadrant = m.to_bits();
    let k = m - ROUNDING_MAGIC;
    let r = (x - k * PIO2_HI) - k * PIO2_LO;
    let r2 = r * r;
    let s = r
        * (1.0
            + r2 * (-1.0 / 6.0
                + r2 * (1.0 / 120.0 + r2 * (-1.0 / 5040.0 + r2 * (1.0 / 362_880.0)))));
    let c = 1.0 + r2 * (-0.5 + r2 * (1.0 / 24.0 + r2 * (-1.0 / 720.0 + r2 * (1.0 / 40_320.0))));
    // Quadrant q: (sin, cos) = (s, c), (c, −s), (−s, −c), (−c, s) for q = 0, 1, 2, 3.
    let swap = quadrant & 1 != 0;
    let (a, b) = if swap { (c, s) } else { (s, c) };
    let sin = if quadrant & 2 != 0 { -a } else { a };
    let cos = if (quadrant + 1) & 2 != 0 { -b } else { b };
    (sin, cos)
}

/// Adding and subtracting 1.5·2²³ rounds an `f32` of magnitude below 2²² to the nearest integer
/// (ties to even): the sum's unit in the last place is 1. Two additions, no conversion, no branch.
pub(crate) const ROUNDING_MAGIC: f32 = 12_582_912.0;

/// Nearest integer to `t` (|t| < 2²²), as `f32`.
#[inline(always)]
fn round_to_int(t: f32) -> f32 {
    (t + ROUNDING_MAGIC) - ROUNDING_MAGIC
}

/// Wraps an angle to `[-π, π]`: `a − 2π·round(a / 2π)`, without branches. Exact for the sums this
/// crate forms; meaningless (but finite) beyond |a| ≈ 10⁷.
#[inline(always)]
#[must_use]
pub fn wrap_angle(a: f32) -> f32 {
    const TAU: f32 = 2.0 * PI;
    a - TAU * round_to_int(a * (1.0 / TAU))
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

    /// `atan2` as first written, with `f32::max`/`min`: the selects that replaced them (issue 17)
    /// must give the same bits everywhere, NaN, infinities, zeros and subnormals included.
    fn atan2_with_max_min(y: f32, x: f32) -> f32 {
        let (ax, ay) = (x.abs(), y.abs());
        let (hi, lo) = (ax.max(ay), ax.min(ay));
        let t = lo / if hi > 0.0 { hi } else { 1.0 };
        let s = t * t;
        let p = ATAN_COEFFS.iter().rev().fold(0.0, |p, &c| p * s + c);
        let mut a = p * t;
        if ay > ax {
            a = FRAC_PI_2 - a;
        }
        if x < 0.0 {
            a = PI - a;
        }
        if x.is_nan() || y.is_nan() {
            a = f32::NAN;
        }
        a.copysign(y)
    }

    #[test]
    fn atan2_same_bits_as_with_max_min() {
        let same = |y: f32, x: f32| {
            let (got, want) = (atan2(y, x), atan2_with_max_min(y, x));
            assert_eq!(got.to_bits(), want.to_bits(), "atan2({y:e}, {x:e})");
        };
        let special = [
            0.0f32,
            f32::MIN_POSITIVE,
            1e-40,
            1.0,
            f32::MAX,
            f32::INFINITY,
            f32::NAN,
        ];
        for a in special.into_iter().flat_map(|v| [v, -v]) {
            for b in special.into_iter().flat_map(|v| [v, -v]) {
                same(a, b);
            }
        }
        let mut seed = 0x9e37_79b9u32;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            f32::from_bits(seed)
        };
        for _ in 0..200_000 {
            same(next(), next());
        }
        // Equal magnitudes, where the selects and max/min could first differ.
        for i in 0..1000 {
            let v = i as f32 * 0.37;
            same(v, -v);
            same(-v, v);
        }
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
    fn sin_cos_matches_std() {
        let mut worst = 0.0f64;
        for i in -200_000..=200_000 {
            let x = i as f32 * 5e-4;
            let (s, c) = sin_cos(x);
            let (ws, wc) = (x as f64).sin_cos();
            worst = worst.max((s as f64 - ws).abs()).max((c as f64 - wc).abs());
        }
        assert!(worst < 2.5e-7, "worst sin/cos error {worst}");
        // Outside the reduction range the platform's functions take over.
        let (s, c) = sin_cos(1.0e6);
        assert!((s as f64 - 1.0e6f64.sin()).abs() < 1e-3 && (c * c + s * s - 1.0).abs() < 1e-5);
        assert!(sin_cos(f32::NAN).0.is_nan());
        assert!(sin_cos(f32::INFINITY).0.is_nan());
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
    }

    #[test]
    fn wrap_angle_range() {
        for i in -3000..=3000 {
            let a = i as f32 * 0.031;
            let w = wrap_angle(a);
            assert!((-PI - 1e-6..=PI + 1e-6).contains(&w), "{a} -> {w}");
            let d = (w - a) / (2.0 * PI);
            assert!((d - d.round()).abs() < 1e-4);
        }
    }
}
