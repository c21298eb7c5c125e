//! [`V8`]: eight `f32`s operated on element by element, the lane type on x86-64.
//!
//! Each operation is a loop over the eight elements that LLVM turns into the vector instructions
//! of the function it is inlined into: AVX inside the batch's AVX2 build, SSE2 in the baseline
//! one. A library lane type (`wide::f32x8`) chooses its instructions when it is compiled, for the
//! whole build, so inside the AVX2 build its eight lanes stayed two SSE registers. Callgrind,
//! `ik_count columns-auto` (20 000 random reachable targets, the limit search inlined into both
//! builds): 6.74 M instructions with `wide`, 5.86 M with this type; `columns-grid` 54.0 M and
//! 47.8 M (issue 17).
//!
//! A mask is a `V8` too: every bit set in a true lane, none in a false one, as the comparisons
//! leave it.

use core::ops::{Add, BitAnd, BitAndAssign, BitOr, BitOrAssign, BitXor, Div, Mul, Sub};

/// Eight `f32` lanes.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
pub(crate) struct V8(pub(super) [f32; 8]);

/// One operation over the eight lanes.
#[inline(always)]
fn each(f: impl Fn(usize) -> f32) -> V8 {
    let mut out = [0.0f32; 8];
    for (l, o) in out.iter_mut().enumerate() {
        *o = f(l);
    }
    V8(out)
}

/// The mask of a `bool`.
#[inline(always)]
fn truth(b: bool) -> f32 {
    f32::from_bits(if b { u32::MAX } else { 0 })
}

impl V8 {
    /// Every lane `x`.
    #[inline(always)]
    pub(crate) fn splat(x: f32) -> Self {
        Self([x; 8])
    }

    /// The lanes of `a`.
    #[inline(always)]
    pub(crate) const fn new(a: [f32; 8]) -> Self {
        Self(a)
    }

    /// The lanes as an array.
    #[inline(always)]
    pub(crate) const fn to_array(self) -> [f32; 8] {
        self.0
    }

    /// `self < rhs` lane by lane.
    #[inline(always)]
    pub(crate) fn cmp_lt(self, rhs: Self) -> Self {
        each(|l| truth(self.0[l] < rhs.0[l]))
    }

    /// `self > rhs` lane by lane.
    #[inline(always)]
    pub(crate) fn cmp_gt(self, rhs: Self) -> Self {
        each(|l| truth(self.0[l] > rhs.0[l]))
    }

    /// `self <= rhs` lane by lane.
    #[inline(always)]
    pub(crate) fn cmp_le(self, rhs: Self) -> Self {
        each(|l| truth(self.0[l] <= rhs.0[l]))
    }

    /// `self >= rhs` lane by lane.
    #[inline(always)]
    pub(crate) fn cmp_ge(self, rhs: Self) -> Self {
        each(|l| truth(self.0[l] >= rhs.0[l]))
    }

    /// `self == rhs` lane by lane.
    #[inline(always)]
    pub(crate) fn cmp_eq(self, rhs: Self) -> Self {
        each(|l| truth(self.0[l] == rhs.0[l]))
    }

    /// Whether each lane is NaN.
    #[inline(always)]
    pub(crate) fn is_nan(self) -> Self {
        each(|l| truth(self.0[l].is_nan()))
    }

    /// `if self { t } else { f }` lane by lane, `self` a mask.
    #[inline(always)]
    pub(crate) fn blend(self, t: Self, f: Self) -> Self {
        each(|l| {
            if self.0[l].to_bits() != 0 {
                t.0[l]
            } else {
                f.0[l]
            }
        })
    }

    /// The magnitude of each lane (the sign bit cleared).
    #[inline(always)]
    pub(crate) fn abs(self) -> Self {
        each(|l| f32::from_bits(self.0[l].to_bits() & 0x7fff_ffff))
    }

    /// Each lane's magnitude with the sign of `sign`'s lane.
    #[inline(always)]
    pub(crate) fn copysign(self, sign: Self) -> Self {
        each(|l| {
            f32::from_bits(
                (self.0[l].to_bits() & 0x7fff_ffff) | (sign.0[l].to_bits() & 0x8000_0000),
            )
        })
    }

    /// The square root of each lane (IEEE, correctly rounded, as the scalar [`super::super::sqrt`]).
    #[inline(always)]
    pub(crate) fn sqrt(self) -> Self {
        each(|l| super::super::sqrt(self.0[l]))
    }

    /// The sign bit of each lane, lane `l` in bit `l`.
    #[inline(always)]
    pub(crate) fn move_mask(self) -> u32 {
        let mut bits = 0;
        for l in 0..8 {
            bits |= (self.0[l].to_bits() >> 31) << l;
        }
        bits
    }

    /// Whether no lane of the mask is true.
    #[inline(always)]
    pub(crate) fn none(self) -> bool {
        // An or over the lanes' bits, which LLVM reduces in a few vector instructions (the
        // sign-bit gather of `move_mask` stays a loop of fifteen).
        self.0.iter().fold(0, |acc, x| acc | x.to_bits()) >> 31 == 0
    }
}

macro_rules! arithmetic {
    ($($op:ident $f:ident $sym:tt),*) => {$(
        impl $op for V8 {
            type Output = Self;
            #[inline(always)]
            fn $f(self, rhs: Self) -> Self {
                each(|l| self.0[l] $sym rhs.0[l])
            }
        }
    )*};
}

arithmetic!(Add add +, Sub sub -, Mul mul *, Div div /);

macro_rules! bitwise {
    ($($op:ident $f:ident $sym:tt),*) => {$(
        impl $op for V8 {
            type Output = Self;
            #[inline(always)]
            fn $f(self, rhs: Self) -> Self {
                each(|l| f32::from_bits(self.0[l].to_bits() $sym rhs.0[l].to_bits()))
            }
        }
    )*};
}

bitwise!(BitAnd bitand &, BitOr bitor |, BitXor bitxor ^);

impl BitAndAssign for V8 {
    #[inline(always)]
    fn bitand_assign(&mut self, rhs: Self) {
        *self = *self & rhs;
    }
}

impl BitOrAssign for V8 {
    #[inline(always)]
    fn bitor_assign(&mut self, rhs: Self) {
        *self = *self | rhs;
    }
}
