//! The in-limit tool pitch nearest the preferred one, exactly, with bounded work.
//!
//! For one target the pitches that keep every joint within its limits form a finite union of
//! closed intervals. The pitch nearest the preference is the preference itself (when it is in the
//! set) or an end of one of those intervals, and every end is a pitch at which one constraint is
//! exactly active. Each such pitch has a closed form:
//!
//! * reach / elbow limit, |θ3| = m: the wrist is at |w|² = L1² + L2² + 2 L1 L2 cos m from the
//!   shoulder, so cos(φ − ψ) = (P² + L3² − |w|²) / (2 L3 P): two pitches, ψ ± δ.
//! * shoulder limit, θ2 = α: the elbow is at E = L1·(cos α, sin α); the wrist is where the circle of
//!   radius L2 about E meets the circle of radius L3 about the target: up to two pitches.
//! * wrist limit, θ4 = β: target = E + R(φ)·v with v = (L3 + L2 cos β, −L2 sin β), so E is where
//!   the circle of radius L1 about the shoulder meets the circle of radius |v| about the target,
//!   and φ = dir(target − E) − dir(v): up to two pitches.
//!
//! (The reach-over branch mirrors the plane, θ2 ↦ π − θ2, θ3 ↦ −θ3, θ4 ↦ −θ4, so its limits add
//! their mirrored values to the list.) At most [`MAX_CANDIDATES`] pitches are built — no iteration —
//! then tried nearest-first until one leaves some branch within every limit.
//!
//! Pitches are carried as unit vectors (cos φ, sin φ), so building them needs only square roots.
//!
//! A target can be in limits only within the limit check's slack ([`crate::arm::LIMIT_SLACK`]):
//! fixed pitches then pass, yet no pitch puts the joint exactly on its limit (the shoulder's best
//! is −0.04° against a 0° limit). So when no boundary pitch of the limits themselves gives a pose
//! on or inside them, the solver also tries the boundaries of the limits widened by 0.99 of the
//! slack ([`LimitGeometry::widened`]; the last hundredth keeps the boundary pose clear of the
//! check's edge, where a nearly tangent limit leaves the pitch ill-conditioned) and keeps the
//! nearer, so auto agrees with the fixed pitches whose poses use up to 0.99 of the slack.

use crate::joints::Joint;
use crate::math::{PI, atan2, sin_cos, sqrt};

/// Upper bound on candidate pitches for one target.
pub(crate) const MAX_CANDIDATES: usize = 24;

/// A pitch as a unit vector (cos φ, sin φ).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Dir {
    pub c: f32,
    pub s: f32,
}

impl Dir {
    /// Rotates by the angle whose cosine and sine are given.
    #[inline]
    pub(crate) fn rotated(self, c: f32, s: f32) -> Dir {
        Dir {
            c: self.c * c - self.s * s,
            s: self.s * c + self.c * s,
        }
    }

    /// The angle of this direction (rad).
    #[inline]
    pub fn angle(self) -> f32 {
        atan2(self.s, self.c)
    }
}

/// Constants of the limit geometry, derived once per arm.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LimitGeometry {
    /// Upper arm and forearm lengths (cm).
    pub l1: f32,
    pub l2: f32,
    /// Wrist distances squared at which some elbow limit or the reach is active, distinct.
    pub w_sq: [f32; 4],
    pub w_sq_len: usize,
    /// Elbow positions L1·(cos α, sin α) at the shoulder limits, front and mirrored, distinct.
    pub elbows: [[f32; 2]; 4],
    pub elbows_len: usize,
    /// The vector v (and its length) at the wrist limits, front and mirrored, distinct.
    pub wrist_v: [[f32; 3]; 4],
    pub wrist_v_len: usize,
}

/// Appends `v` to `list[..*len]` unless an equal entry (within 1e-6 relative) is there already: an
/// arm with symmetric limits has mirrored constraints that coincide with the front ones.
fn push_distinct<const N: usize, const M: usize>(
    list: &mut [[f32; M]; N],
    len: &mut usize,
    v: [f32; M],
) {
    let same = |a: &[f32; M]| {
        a.iter()
            .zip(&v)
            .all(|(x, y)| (x - y).abs() <= 1e-6 * (1.0 + y.abs()))
    };
    if !list[..*len].iter().any(same) && *len < N {
        list[*len] = v;
        *len += 1;
    }
}

impl LimitGeometry {
    /// The geometry of `arm`'s limits, each joint's range widened by `widen` (rad) at both ends.
    pub fn widened(arm: &crate::Arm, widen: f32) -> Self {
        let mut arm = *arm;
        for limit in &mut arm.limits {
            limit.min -= widen;
            limit.max += widen;
        }
        Self::new(&arm)
    }

    pub fn new(arm: &crate::Arm) -> Self {
        let (l1, l2, l3) = (arm.l1, arm.l2, arm.l3);
        let e = arm.limit(Joint::Elbow);
        let w_sq = |m: f32| l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * sin_cos(m).1;
        let s = arm.limit(Joint::Shoulder);
        let elbow_at = |a: f32| {
            let (sa, ca) = sin_cos(a);
            [l1 * ca, l1 * sa]
        };
        let w = arm.limit(Joint::WristPitch);
        let v_at = |b: f32| {
            let (sb, cb) = sin_cos(b);
            let v = [l3 + l2 * cb, -l2 * sb];
            [v[0], v[1], sqrt(v[0] * v[0] + v[1] * v[1])]
        };
        let mut g = Self {
            l1,
            l2,
            w_sq: [[0.0; 1]; 4].map(|a| a[0]),
            w_sq_len: 0,
            elbows: [[0.0; 2]; 4],
            elbows_len: 0,
            wrist_v: [[0.0; 3]; 4],
            wrist_v_len: 0,
        };
        let mut w_list = [[0.0f32; 1]; 4];
        let w_max = if e.min <= 0.0 && e.max >= 0.0 {
            (l1 + l2) * (l1 + l2)
        } else {
            w_sq(e.min.abs().min(e.max.abs()))
        };
        for v in [w_max, w_sq(e.min.abs()), w_sq(e.max.abs())] {
            push_distinct(&mut w_list, &mut g.w_sq_len, [v]);
        }
        g.w_sq = w_list.map(|a| a[0]);
        for a in [s.min, s.max, PI - s.min, PI - s.max] {
            push_distinct(&mut g.elbows, &mut g.elbows_len, elbow_at(a));
        }
        for b in [w.min, w.max, -w.min, -w.max] {
            push_distinct(&mut g.wrist_v, &mut g.wrist_v_len, v_at(b));
        }
        g
    }
}

/// Intersections of the circle (centre `a`, radius `ra`) with the circle (centre `b`, radius `rb`),
/// and whether they exist (tangent circles, `h2` a hair negative from rounding, still meet once).
/// Branch-free, so a loop over targets can vectorise it.
#[inline(always)]
fn circles(a: [f32; 2], ra: f32, b: [f32; 2], rb: f32) -> ([[f32; 2]; 2], bool) {
    let dx = b[0] - a[0];
    let dy = b[1] - a[1];
    let d2 = dx * dx + dy * dy;
    let d = sqrt(d2);
    let along = (ra * ra - rb * rb + d2) / (2.0 * d);
    let h2 = ra * ra - along * along;
    // (With NaN either way: a NaN construction is dropped by `is_unit` whatever `meet` says.)
    let meet = (d2 > 1e-12) & (h2 >= -1e-4 * ra * ra);
    let h = sqrt(h2.max(0.0));
    let (ux, uy) = (dx / d, dy / d);
    let mx = a[0] + along * ux;
    let my = a[1] + along * uy;
    let at = |sgn: f32| [mx - sgn * h * uy, my + sgn * h * ux];
    ([at(1.0), at(-1.0)], meet)
}

/// Whether a constructed pitch is a unit vector (to rounding): a degenerate construction yields NaN
/// and is dropped.
#[inline(always)]
fn is_unit(d: Dir) -> bool {
    let n = d.c * d.c + d.s * d.s;
    (n - 1.0).abs() < 1e-3
}

/// The target's place in its vertical plane, as the candidate constructions use it.
#[derive(Clone, Copy)]
pub(crate) struct PlanarTarget {
    /// (r, h) (cm).
    pub t: [f32; 2],
    /// Its direction ψ from the shoulder.
    pub psi: Dir,
    /// 1 / (2 L3 P) and P² + L3².
    pub k: f32,
    pub base: f32,
}

impl PlanarTarget {
    /// For the target (r, h) at distance `dist` (> 1e-6) from the shoulder.
    #[inline(always)]
    pub fn new(l3: f32, r: f32, h: f32, dist: f32) -> Self {
        Self {
            t: [r, h],
            psi: Dir {
                c: r / dist,
                s: h / dist,
            },
            k: 1.0 / (2.0 * l3 * dist),
            base: dist * dist + l3 * l3,
        }
    }

    /// The two pitches at which the wrist is at |w|² = `w_sq` (reach and elbow limits), each with
    /// whether it exists.
    #[inline(always)]
    pub fn reach_pair(&self, w_sq: f32) -> [(Dir, bool); 2] {
        let c = (self.base - w_sq) * self.k;
        let within = (-1.0..=1.0).contains(&c);
        let s = sqrt((1.0 - c) * (1.0 + c));
        let (a, b) = (self.psi.rotated(c, s), self.psi.rotated(c, -s));
        [(a, within & is_unit(a)), (b, within & is_unit(b))]
    }

    /// The two pitches at which the shoulder sits on the limit putting the elbow at `elbow`: the
    /// wrist on both circles, the hand pointing from wrist to target.
    #[inline(always)]
    pub fn shoulder_pair(&self, g: &LimitGeometry, l3: f32, elbow: [f32; 2]) -> [(Dir, bool); 2] {
        let t = self.t;
        let (w, meet) = circles(elbow, g.l2, t, l3);
        let inv_l3 = 1.0 / l3;
        let dir = |w: [f32; 2]| {
            let d = Dir {
                c: (t[0] - w[0]) * inv_l3,
                s: (t[1] - w[1]) * inv_l3,
            };
            (d, meet & is_unit(d))
        };
        [dir(w[0]), dir(w[1])]
    }

    /// The two pitches at which the wrist sits on the limit of vector `v` (and |v|): the elbow on
    /// both circles, (target − E) rotated back by dir(v).
    #[inline(always)]
    pub fn wrist_pair(&self, g: &LimitGeometry, v: [f32; 3]) -> [(Dir, bool); 2] {
        let t = self.t;
        let usable = v[2] > 1e-6;
        let (vc, vs) = (v[0] / v[2], v[1] / v[2]);
        let (e, meet) = circles([0.0, 0.0], g.l1, t, v[2]);
        let dir = |e: [f32; 2]| {
            let tx = (t[0] - e[0]) / v[2];
            let ty = (t[1] - e[1]) / v[2];
            let d = Dir {
                c: tx * vc + ty * vs,
                s: ty * vc - tx * vs,
            };
            (d, usable & meet & is_unit(d))
        };
        [dir(e[0]), dir(e[1])]
    }
}

/// A fixed-capacity list of candidate pitches.
pub(crate) struct Candidates {
    pub dirs: [Dir; MAX_CANDIDATES],
    pub len: usize,
}

impl Candidates {
    #[inline]
    fn push(&mut self, (d, ok): (Dir, bool)) {
        if ok && self.len < MAX_CANDIDATES {
            self.dirs[self.len] = d;
            self.len += 1;
        }
    }

    /// Every pitch at which a limit of some branch is exactly active, for the target (r, h) at
    /// distance `dist` from the shoulder: the reach and elbow limits, the shoulder's, the wrist's,
    /// in that order. Each construction is branch-free (its existence a flag), the shape a
    /// structure-of-arrays version over many targets needs.
    pub fn build(g: &LimitGeometry, l3: f32, r: f32, h: f32, dist: f32) -> Self {
        let mut out = Candidates {
            dirs: [Dir { c: 1.0, s: 0.0 }; MAX_CANDIDATES],
            len: 0,
        };
        if dist <= 1e-6 {
            return out;
        }
        let t = PlanarTarget::new(l3, r, h, dist);
        for &w_sq in &g.w_sq[..g.w_sq_len] {
            t.reach_pair(w_sq).into_iter().for_each(|d| out.push(d));
        }
        for &e in &g.elbows[..g.elbows_len] {
            t.shoulder_pair(g, l3, e)
                .into_iter()
                .for_each(|d| out.push(d));
        }
        for &v in &g.wrist_v[..g.wrist_v_len] {
            t.wrist_pair(g, v).into_iter().for_each(|d| out.push(d));
        }
        out
    }
}
