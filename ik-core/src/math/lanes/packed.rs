//! [`Packed`]: the lane type outside x86-64, `wide::f32x8` (simd128 in wasm) behind the same
//! methods as [`super::v8::V8`], so the lane code is written once.
//!
//! Why not `V8` everywhere: in the page's build (wasm, simd128, ik-core at `opt-level = 3` under
//! fat LTO) the element loops compiled to slower code than `wide`'s explicit simd128 — 10⁶
//! Cartesian targets over the reach's cube, auto pitch, three runs each alternating: `wide`
//! 316–371 ms, `V8` 367–434 ms — and 1.5 KB more gzipped wasm (issue 17).

use core::ops::{Add, BitAnd, BitAndAssign, BitOr, BitOrAssign, BitXor, Div, Mul, Sub};

use wide::{CmpEq, CmpGe, CmpGt, CmpLe, CmpLt, f32x8};

/// Eight `f32` lanes.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Packed(f32x8);

impl Packed {
    /// Every lane `x`.
    #[inline(always)]
    pub(crate) fn splat(x: f32) -> Self {
        Self(f32x8::splat(x))
    }

    /// The lanes of `a`.
    #[inline(always)]
    pub(crate) fn new(a: [f32; 8]) -> Self {
        Self(f32x8::new(a))
    }

    /// The lanes as an array.
    #[inline(always)]
    pub(crate) fn to_array(self) -> [f32; 8] {
        self.0.to_array()
    }

    /// `self < rhs` lane by lane.
    #[inline(always)]
    pub(crate) fn cmp_lt(self, rhs: Self) -> Self {
        Self(self.0.cmp_lt(rhs.0))
    }

    /// `self > rhs` lane by lane.
    #[inline(always)]
    pub(crate) fn cmp_gt(self, rhs: Self) -> Self {
        Self(self.0.cmp_gt(rhs.0))
    }

    /// `self <= rhs` lane by lane.
    #[inline(always)]
    pub(crate) fn cmp_le(self, rhs: Self) -> Self {
        Self(self.0.cmp_le(rhs.0))
    }

    /// `self >= rhs` lane by lane.
    #[inline(always)]
    pub(crate) fn cmp_ge(self, rhs: Self) -> Self {
        Self(self.0.cmp_ge(rhs.0))
    }

    /// `self == rhs` lane by lane.
    #[inline(always)]
    pub(crate) fn cmp_eq(self, rhs: Self) -> Self {
        Self(self.0.cmp_eq(rhs.0))
    }

    /// Whether each lane is NaN.
    #[inline(always)]
    pub(crate) fn is_nan(self) -> Self {
        Self(self.0.is_nan())
    }

    /// `if self { t } else { f }` lane by lane, `self` a mask.
    #[inline(always)]
    pub(crate) fn blend(self, t: Self, f: Self) -> Self {
        Self(self.0.blend(t.0, f.0))
    }

    /// The magnitude of each lane.
    #[inline(always)]
    pub(crate) fn abs(self) -> Self {
        Self(self.0.abs())
    }

    /// Each lane's magnitude with the sign of `sign`'s lane.
    #[inline(always)]
    pub(crate) fn copysign(self, sign: Self) -> Self {
        Self(self.0.copysign(sign.0))
    }

    /// The square root of each lane (IEEE, correctly rounded).
    #[inline(always)]
    pub(crate) fn sqrt(self) -> Self {
        Self(self.0.sqrt())
    }

    /// The sign bit of each lane, lane `l` in bit `l`.
    #[inline(always)]
    pub(crate) fn move_mask(self) -> u32 {
        self.0.move_mask() as u32
    }

    /// Whether no lane of the mask is true.
    #[inline(always)]
    pub(crate) fn none(self) -> bool {
        self.0.none()
    }
}

macro_rules! delegate {
    ($($op:ident $f:ident),*) => {$(
        impl $op for Packed {
            type Output = Self;
            #[inline(always)]
            fn $f(self, rhs: Self) -> Self {
                Self($op::$f(self.0, rhs.0))
            }
        }
    )*};
}

delegate!(Add add, Sub sub, Mul mul, Div div, BitAnd bitand, BitOr bitor, BitXor bitxor);

impl BitAndAssign for Packed {
    #[inline(always)]
    fn bitand_assign(&mut self, rhs: Self) {
        *self = *self & rhs;
    }
}

impl BitOrAssign for Packed {
    #[inline(always)]
    fn bitor_assign(&mut self, rhs: Self) {
        *self = *self | rhs;
    }
}

#[cfg(test)]
mod tests {
    use super::super::v8::V8;
    use super::*;

    /// Every operation gives the bits `V8`'s does (NaN for NaN), over special and random values,
    /// so the two lane types are one lane type to the code above them.
    #[test]
    fn every_operation_is_v8s_bit_for_bit() {
        let specials = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            1e-40,
            -3.5,
            7.25,
        ];
        let mut seed = 0x51ed_270bu32;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            seed
        };
        let same = |a: [f32; 8], b: [f32; 8], what: &str| {
            for l in 0..8 {
                assert!(
                    a[l].to_bits() == b[l].to_bits() || (a[l].is_nan() && b[l].is_nan()),
                    "{what}, lane {l}: {} against {}",
                    a[l],
                    b[l]
                );
            }
        };
        for round in 0..4000 {
            let a: [f32; 8] = core::array::from_fn(|l| {
                if round < 100 {
                    specials[(round + l) % specials.len()]
                } else {
                    f32::from_bits(next())
                }
            });
            let b: [f32; 8] = core::array::from_fn(|l| {
                if round < 100 {
                    specials[(round / specials.len() + 3 * l) % specials.len()]
                } else if round < 2000 {
                    (next() as f32 / u32::MAX as f32 - 0.5) * 10.0
                } else {
                    f32::from_bits(next())
                }
            });
            let (pa, pb, va, vb) = (Packed::new(a), Packed::new(b), V8::new(a), V8::new(b));
            let m = pa.cmp_lt(pb);
            let vm = va.cmp_lt(vb);
            same(m.to_array(), vm.to_array(), "<");
            same(pa.cmp_gt(pb).to_array(), va.cmp_gt(vb).to_array(), ">");
            same(pa.cmp_le(pb).to_array(), va.cmp_le(vb).to_array(), "<=");
            same(pa.cmp_ge(pb).to_array(), va.cmp_ge(vb).to_array(), ">=");
            same(pa.cmp_eq(pb).to_array(), va.cmp_eq(vb).to_array(), "==");
            same(pa.is_nan().to_array(), va.is_nan().to_array(), "is_nan");
            same(
                m.blend(pa, pb).to_array(),
                vm.blend(va, vb).to_array(),
                "blend",
            );
            same(pa.abs().to_array(), va.abs().to_array(), "abs");
            same(
                pa.copysign(pb).to_array(),
                va.copysign(vb).to_array(),
                "copysign",
            );
            same(pa.sqrt().to_array(), va.sqrt().to_array(), "sqrt");
            same((pa + pb).to_array(), (va + vb).to_array(), "+");
            same((pa - pb).to_array(), (va - vb).to_array(), "-");
            same((pa * pb).to_array(), (va * vb).to_array(), "*");
            same((pa / pb).to_array(), (va / vb).to_array(), "/");
            same((pa & pb).to_array(), (va & vb).to_array(), "&");
            same((pa | pb).to_array(), (va | vb).to_array(), "|");
            same((pa ^ pb).to_array(), (va ^ vb).to_array(), "^");
            let (mut pc, mut vc) = (pa, va);
            pc &= pb;
            vc &= vb;
            same(pc.to_array(), vc.to_array(), "&=");
            pc |= pa;
            vc |= va;
            same(pc.to_array(), vc.to_array(), "|=");
            assert_eq!(m.move_mask(), vm.move_mask(), "move_mask");
            assert_eq!(m.none(), vm.none(), "none");
            same(
                Packed::splat(a[0]).to_array(),
                V8::splat(a[0]).to_array(),
                "splat",
            );
        }
    }
}
