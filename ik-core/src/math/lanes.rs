//! The scalar functions of [`super`] over eight lanes at once ([`V`]), for the batch's limit
//! search.
//!
//! Each function performs its scalar twin's IEEE operations in the same order, so every lane's
//! result has the same bits as the scalar call. Two rules keep it so: [`neg`] flips the sign bit
//! as the scalar `-x` does (a subtraction `0 − x` would turn −0 into +0), and no fused
//! multiply-add.

#[cfg(any(test, not(target_arch = "x86_64")))]
mod packed;
#[cfg(any(test, target_arch = "x86_64"))]
mod v8;

use super::{ATAN_COEFFS, FRAC_PI_2, PI, ROUNDING_MAGIC};

/// Eight `f32`s: element loops on x86-64 (AVX inside the batch's AVX2 build), `wide`'s
/// explicit SIMD elsewhere (simd128 in wasm); `lanes/packed.rs` says why.
#[cfg(target_arch = "x86_64")]
pub(crate) type V = v8::V8;
/// Eight `f32`s: element loops on x86-64 (AVX inside the batch's AVX2 build), `wide`'s
/// explicit SIMD elsewhere (simd128 in wasm); `lanes/packed.rs` says why.
#[cfg(not(target_arch = "x86_64"))]
pub(crate) type V = packed::Packed;

/// A lane mask: all bits set where true.
pub(crate) type Mask = V;

/// `-x` lane by lane (the sign bit flipped, as the scalar `-` does).
#[inline(always)]
pub(crate) fn neg(x: V) -> V {
    x ^ V::splat(-0.0)
}

/// `if m { t } else { f }` lane by lane.
#[inline(always)]
pub(crate) fn pick(m: Mask, t: V, f: V) -> V {
    m.blend(t, f)
}

/// All lanes true.
#[inline(always)]
pub(crate) fn all_true() -> Mask {
    V::splat(f32::from_bits(u32::MAX))
}

/// The mask of a `bool` per lane.
#[cfg(test)]
fn mask(b: [bool; 8]) -> Mask {
    V::new(b.map(|t| f32::from_bits(if t { u32::MAX } else { 0 })))
}

/// The `bool` per lane of a mask.
#[inline(always)]
pub(crate) fn bools(m: Mask) -> [bool; 8] {
    let bits = m.move_mask();
    core::array::from_fn(|l| (bits >> l) & 1 != 0)
}

/// `!m`.
#[inline(always)]
pub(crate) fn not(m: Mask) -> Mask {
    m ^ all_true()
}

/// [`super::atan2`].
#[inline(always)]
pub(crate) fn atan2(y: V, x: V) -> V {
    let ax = x.abs();
    let ay = y.abs();
    let y_larger = ay.cmp_gt(ax);
    let hi = pick(y_larger, ay, ax);
    let lo = pick(y_larger, ax, ay);
    let t = lo / pick(hi.cmp_gt(V::splat(0.0)), hi, V::splat(1.0));
    let s = t * t;
    let c = &ATAN_COEFFS;
    let p = V::splat(c[7]);
    let p = p * s + V::splat(c[6]);
    let p = p * s + V::splat(c[5]);
    let p = p * s + V::splat(c[4]);
    let p = p * s + V::splat(c[3]);
    let p = p * s + V::splat(c[2]);
    let p = p * s + V::splat(c[1]);
    let p = p * s + V::splat(c[0]);
    let a = p * t;
    let a = pick(y_larger, V::splat(FRAC_PI_2) - a, a);
    let a = pick(x.cmp_lt(V::splat(0.0)), V::splat(PI) - a, a);
    let a = pick(x.is_nan() | y.is_nan(), V::splat(f32::NAN), a);
    a.copysign(y)
}

/// [`super::wrap_angle`].
#[inline(always)]
pub(crate) fn wrap_angle(a: V) -> V {
    const TAU: f32 = 2.0 * PI;
    let magic = V::splat(ROUNDING_MAGIC);
    a - V::splat(TAU) * ((a * V::splat(1.0 / TAU) + magic) - magic)
}

/// `x.clamp(lo, hi)` (NaN stays NaN).
#[inline(always)]
pub(crate) fn clamp(x: V, lo: f32, hi: f32) -> V {
    let x = pick(x.cmp_lt(V::splat(lo)), V::splat(lo), x);
    pick(x.cmp_gt(V::splat(hi)), V::splat(hi), x)
}

/// `x.max(0.0)` for an `x` that is never −0: NaN gives 0, as `f32::max` does.
#[inline(always)]
pub(crate) fn max0(x: V) -> V {
    pick(x.cmp_gt(V::splat(0.0)), x, V::splat(0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Values that exercise every branch of the scalar functions: signs, zeros, the quadrants'
    /// edges, subnormals, infinities, NaN, and a spread of ordinary magnitudes.
    fn specials() -> [f32; 24] {
        [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.5,
            -0.5,
            2.0,
            -3.0,
            1e-40,
            -1e-40,
            1e-20,
            -7.5,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            PI,
            -PI,
            FRAC_PI_2,
            3.0 * PI,
            -5.5 * PI,
            12.5,
            0.999_999_9,
            123_456.7,
            -1e6,
        ]
    }

    #[test]
    fn every_lane_is_the_scalar_function_bit_for_bit() {
        let sp = specials();
        let mut seed = 0x1234_5678u32;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            seed
        };
        let mut checked = 0;
        for round in 0..40_000 {
            let ys: [f32; 8] = core::array::from_fn(|l| {
                if round < 600 {
                    sp[(round + l) % sp.len()]
                } else {
                    (next() as f32 / u32::MAX as f32 - 0.5) * 100.0
                }
            });
            let xs: [f32; 8] = core::array::from_fn(|l| {
                if round < 600 {
                    sp[(round / sp.len() + 3 * l) % sp.len()]
                } else if round < 20_000 {
                    (next() as f32 / u32::MAX as f32 - 0.5) * 100.0
                } else {
                    f32::from_bits(next())
                }
            });
            let at = atan2(V::new(ys), V::new(xs)).to_array();
            let wr = wrap_angle(V::new(xs)).to_array();
            let cl = clamp(V::new(xs), -1.0, 1.0).to_array();
            let ng = neg(V::new(xs)).to_array();
            for l in 0..8 {
                let same =
                    |a: f32, b: f32| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
                assert!(
                    same(at[l], super::super::atan2(ys[l], xs[l])),
                    "atan2({}, {})",
                    ys[l],
                    xs[l]
                );
                if xs[l].abs() < 1e7 {
                    assert!(
                        same(wr[l], super::super::wrap_angle(xs[l])),
                        "wrap {}",
                        xs[l]
                    );
                }
                assert!(same(cl[l], xs[l].clamp(-1.0, 1.0)), "clamp {}", xs[l]);
                assert!(same(ng[l], -xs[l]), "neg {}", xs[l]);
                checked += 1;
            }
        }
        assert_eq!(checked, 320_000);
    }

    #[test]
    fn masks_round_trip() {
        let b = [true, false, false, true, true, false, true, false];
        assert_eq!(bools(mask(b)), b);
        assert_eq!(bools(not(mask(b))), b.map(|t| !t));
    }
}
