//! The exact in-limit pitch search (`Solver::constrained`, see [`crate::kinematics::pitch`]) over
//! [`LANES`] targets at once, for the batch's targets whose reaching pitch breaks a limit.
//!
//! The scalar search builds every boundary pitch, then tries them nearest-first and stops at the
//! first that leaves some branch within every limit. Here every lane takes, round by round, its
//! own nearest untried candidate, and all lanes try theirs together in one vector: the same
//! constructions, the same order of candidates and nudges per lane, the same IEEE operations in
//! the same order (`math/lanes.rs`), so the same bits as `solve_near`.
//!
//! First every candidate that is in range yet clearly outside the limits on every open branch
//! (`Solver::clearly_outside`, here per lane) is struck off: the scalar search tries it, finds no
//! pose and does not nudge it, so the order of the rest is unchanged. Then, after [`ROUNDS`]
//! rounds, the lanes still searching go to the scalar search. Measured with callgrind (issue 17;
//! `ik_count`, instructions a target on random reachable ones / a point of the 46³ grid over the
//! workspace box): before the strike-off, two rounds settled nearly every lane, 266 / 374 (one
//! round settled almost nothing, the nearest candidate being usually the reaching pitch that has
//! just failed: 632 / 744 in the stop before). With it the first round goes to a candidate that
//! may hold: one round 254 / 368 (249 / 362 with the clear test's ranges built in
//! `Solver::new`), two 254 / 385, three 254 / 404. A lane with no in-limit pose tries every
//! candidate of both passes, and eight such lanes in step are no cheaper than one at a time, so
//! the rounds stay few.

use crate::Solver;
use crate::joints::Joints;
use crate::kinematics::inverse::SearchConstants;
use crate::kinematics::pitch::{LimitGeometry, MAX_CANDIDATES};
use crate::kinematics::target::{Branch, Elbow, Reach};
use crate::math::PI;
use crate::math::lanes::{
    Mask, V, all_true, atan2, bools, clamp, max0, neg, not, pick, wrap_angle,
};

use super::{KernelConstants, LANES};

/// Targets of one batch waiting for the search, gathered from the lane kernel's blocks until
/// [`LANES`] are there, so every search runs on full vectors.
pub(super) struct Pending {
    /// Each target's place in the batch.
    pub index: [usize; LANES],
    pub x: [f32; LANES],
    pub y: [f32; LANES],
    pub z: [f32; LANES],
    pub len: usize,
}

impl Pending {
    pub const fn new() -> Self {
        Self {
            index: [0; LANES],
            x: [0.0; LANES],
            y: [0.0; LANES],
            z: [0.0; LANES],
            len: 0,
        }
    }

    /// Adds a target; `true` when the block is full.
    pub fn push(&mut self, index: usize, x: f32, y: f32, z: f32) -> bool {
        let l = self.len;
        self.index[l] = index;
        self.x[l] = x;
        self.y[l] = y;
        self.z[l] = z;
        self.len += 1;
        self.len == LANES
    }

    /// Fills the unused lanes with copies of the first target (their answers are dropped), so
    /// they compute nothing unusual.
    pub fn pad(&mut self) {
        for l in self.len..LANES {
            self.x[l] = self.x[0];
            self.y[l] = self.y[0];
            self.z[l] = self.z[0];
        }
    }
}

/// Whether the lanes strike off the clearly outside candidates before their rounds: on x86-64
/// (`V8`, AVX in the AVX2 build), where it pays (above). In wasm (`wide`'s simd128) it did not:
/// 10⁶ Cartesian targets over the reach's cube in Node, the page's settings, nine interleaved
/// rounds, fastest of each 232–241 ms without it (two rounds) against 237–252 ms with it (one
/// round), and it made the page's first load 765 B larger gzipped (996 273 → 997 038 B), which
/// the page's budget can hardly spare.
const STRIKE_OFF: bool = cfg!(target_arch = "x86_64");

/// Rounds of candidates the lanes try together before the lanes still searching are handed to
/// the scalar search: a lane that finds its pose mostly finds it in the first round once the
/// clearly outside candidates are struck off (in the first two without), while one with no pose
/// at all would try every candidate of both passes, which eight lanes in step do no faster than
/// one at a time.
const ROUNDS: usize = if STRIKE_OFF { 1 } else { 2 };

/// What the search found, per lane: the joints (rad) where `found`; `unsettled` lanes are for the
/// scalar search.
pub(super) struct Found {
    pub joints: [[f32; LANES]; 4],
    pub found: [bool; LANES],
    pub unsettled: [bool; LANES],
}

/// One pass's answer per lane: the pose and its pitch.
struct Pass {
    joints: [V; 4],
    pitch: V,
    found: Mask,
}

/// Each lane's plane as `Solver::plane` builds it, and which reaches the base leaves open.
struct Planes {
    yaw: V,
    r: V,
    h: V,
    dist: V,
    front: Mask,
    over: Mask,
}

/// A boundary pitch per lane, as a unit vector, and whether it exists.
#[derive(Clone, Copy)]
struct Dir {
    c: V,
    s: V,
    ok: Mask,
}

fn splat(x: f32) -> V {
    V::splat(x)
}

/// `PlanarTarget` of `pitch.rs`, per lane.
struct Target {
    t: [V; 2],
    psi_c: V,
    psi_s: V,
    k: V,
    base: V,
}

/// `Dir::rotated` of `pitch.rs`.
#[inline(always)]
fn rotated(dc: V, ds: V, c: V, s: V) -> (V, V) {
    (dc * c - ds * s, ds * c + dc * s)
}

/// `is_unit` of `pitch.rs`.
#[inline(always)]
fn is_unit(c: V, s: V) -> Mask {
    let n = c * c + s * s;
    (n - splat(1.0)).abs().cmp_lt(splat(1e-3))
}

/// `circles` of `pitch.rs`: the circle about `a` (constant) of radius `ra` against the one about
/// `b` of radius `rb`.
#[inline(always)]
fn circles(a: [f32; 2], ra: f32, b: [V; 2], rb: V) -> ([[V; 2]; 2], Mask) {
    let (a0, a1) = (splat(a[0]), splat(a[1]));
    let dx = b[0] - a0;
    let dy = b[1] - a1;
    let d2 = dx * dx + dy * dy;
    let d = d2.sqrt();
    let along = (splat(ra * ra) - rb * rb + d2) / (splat(2.0) * d);
    let h2 = splat(ra * ra) - along * along;
    let meet = d2.cmp_gt(splat(1e-12)) & h2.cmp_ge(splat(-1e-4 * ra * ra));
    let h = max0(h2).sqrt();
    let (ux, uy) = (dx / d, dy / d);
    let mx = a0 + along * ux;
    let my = a1 + along * uy;
    let at = |sgn: f32| [mx - splat(sgn) * h * uy, my + splat(sgn) * h * ux];
    ([at(1.0), at(-1.0)], meet)
}

impl Target {
    #[inline(always)]
    fn new(l3: f32, r: V, h: V, dist: V) -> Self {
        Self {
            t: [r, h],
            psi_c: r / dist,
            psi_s: h / dist,
            k: splat(1.0) / (splat(2.0 * l3) * dist),
            base: dist * dist + splat(l3 * l3),
        }
    }

    /// `PlanarTarget::reach_pair`.
    #[inline(always)]
    fn reach_pair(&self, w_sq: f32) -> [Dir; 2] {
        let c = (self.base - splat(w_sq)) * self.k;
        let within = splat(-1.0).cmp_le(c) & c.cmp_le(splat(1.0));
        let s = ((splat(1.0) - c) * (splat(1.0) + c)).sqrt();
        let (ac, as_) = rotated(self.psi_c, self.psi_s, c, s);
        let (bc, bs) = rotated(self.psi_c, self.psi_s, c, neg(s));
        [
            Dir {
                c: ac,
                s: as_,
                ok: within & is_unit(ac, as_),
            },
            Dir {
                c: bc,
                s: bs,
                ok: within & is_unit(bc, bs),
            },
        ]
    }

    /// `PlanarTarget::shoulder_pair`.
    #[inline(always)]
    fn shoulder_pair(&self, l2: f32, l3: f32, elbow: [f32; 2]) -> [Dir; 2] {
        let t = self.t;
        let (w, meet) = circles(elbow, l2, t, splat(l3));
        let inv_l3 = splat(1.0 / l3);
        // (Written out rather than `map`, which LLVM leaves a function of its own, compiled
        // without the batch's AVX2; so with `core::array::from_fn` below.)
        let dir = |w: [V; 2]| {
            let c = (t[0] - w[0]) * inv_l3;
            let s = (t[1] - w[1]) * inv_l3;
            Dir {
                c,
                s,
                ok: meet & is_unit(c, s),
            }
        };
        [dir(w[0]), dir(w[1])]
    }

    /// `PlanarTarget::wrist_pair`.
    #[inline(always)]
    fn wrist_pair(&self, l1: f32, v: [f32; 3]) -> [Dir; 2] {
        let t = self.t;
        let usable = v[2] > 1e-6;
        let (vc, vs) = (splat(v[0] / v[2]), splat(v[1] / v[2]));
        let (e, meet) = circles([0.0, 0.0], l1, t, splat(v[2]));
        let v2 = splat(v[2]);
        let ok = if usable { meet } else { splat(0.0) };
        [
            wrist_dir(t, e[0], v2, vc, vs, ok),
            wrist_dir(t, e[1], v2, vc, vs, ok),
        ]
    }
}

impl Solver {
    /// `constrained(plane, preferred, home, None)` for each lane of `p`: targets the lane kernel
    /// found geometric, plain and with auto pitch, yet with no branch within the limits at the
    /// reaching pitch.
    #[cfg_attr(all(feature = "std", target_arch = "x86_64"), inline(always))]
    pub(super) fn search_lanes(&self, k: &KernelConstants, p: &Pending) -> Found {
        let lanes = self.search_planes(p);
        let live = lanes.front | lanes.over;
        if live.none() {
            return Found {
                joints: [[f32::NAN; LANES]; 4],
                found: [false; LANES],
                unsettled: [false; LANES],
            };
        }
        let sc = self.search_constants();
        let a = self.search_pass(k, &sc, &lanes, self.limit_geometry(), live, ROUNDS);
        let joints = a.joints.map(V::to_array);
        let found = bools(a.found);
        let live = bools(live);
        // Settled here: a pose on the limits themselves (to rounding) within the first rounds.
        // Anything else (more candidates to try, the widened limits' pass, no pose at all) is
        // left to the scalar search, which the rounds so far would only have repeated.
        let mut settled = [false; LANES];
        for l in 0..LANES {
            let j = Joints::new(joints[0][l], joints[1][l], joints[2][l], joints[3][l]);
            settled[l] = !live[l] || (found[l] && self.on_limits(&j));
        }
        Found {
            joints,
            found,
            unsettled: settled.map(|s| !s),
        }
    }

    /// Each lane's plane as `Solver::plane` builds it for a plain target off the base axis, and
    /// the base test of `constrained`.
    #[inline(always)]
    fn search_planes(&self, p: &Pending) -> Planes {
        let (x, y) = (V::new(p.x), V::new(p.y));
        let r = (x * x + y * y).sqrt();
        let h = V::new(p.z) - splat(self.arm().base_height);
        let yaw = atan2(y, x);
        let dist = (r * r + h * h).sqrt();
        let c0 = splat(self.centres[0]);
        let (lo, hi) = (splat(self.lo[0]), splat(self.hi[0]));
        Planes {
            yaw,
            r,
            h,
            dist,
            front: within(yaw, c0, lo, hi),
            over: within(yaw + splat(PI), c0, lo, hi),
        }
    }

    /// `nearest_candidate` for the lanes in `live`, for at most `rounds` candidates each: every
    /// boundary pitch of `g` built for every lane, then tried nearest-first, one candidate per
    /// lane per round.
    #[inline(always)]
    fn search_pass(
        &self,
        k: &KernelConstants,
        sc: &SearchConstants,
        lanes: &Planes,
        g: &LimitGeometry,
        live: Mask,
        rounds: usize,
    ) -> Pass {
        let (pc, ps) = (splat(k.cos_pitch), splat(k.sin_pitch));
        // The candidates in `Candidates::build`'s order; a missing one has an infinite gap.
        let mut cand: [Dir; MAX_CANDIDATES] = [Dir {
            c: splat(1.0),
            s: splat(0.0),
            ok: splat(0.0),
        }; MAX_CANDIDATES];
        let mut slots = 0;
        let t = Target::new(self.l3, lanes.r, lanes.h, lanes.dist);
        let mut put = |pair: [Dir; 2]| {
            for d in pair {
                cand[slots] = d;
                slots += 1;
            }
        };
        for &w_sq in &g.w_sq[..g.w_sq_len] {
            put(t.reach_pair(w_sq));
        }
        for &e in &g.elbows[..g.elbows_len] {
            put(t.shoulder_pair(g.l2, self.l3, e));
        }
        for &v in &g.wrist_v[..g.wrist_v_len] {
            put(t.wrist_pair(g.l1, v));
        }
        let mut gap = [splat(f32::INFINITY); MAX_CANDIDATES];
        if STRIKE_OFF {
            // A candidate in range yet clearly outside the limits on every open branch
            // (`Solver::clearly_outside`) would be tried, found wanting and not nudged: it is
            // passed by here, so the rounds go to candidates that may hold. (In the loop that
            // ranks them: as a loop of its own, 276 instructions a target instead of 254.)
            let l3 = splat(self.l3);
            let ranges = self.clear_ranges();
            for (g, d) in gap.iter_mut().zip(&cand[..slots]) {
                let wr = lanes.r - l3 * d.c;
                let wh = lanes.h - l3 * d.s;
                let w_sq = wr * wr + wh * wh;
                let in_range = splat(sc.lo_sq).cmp_le(w_sq) & w_sq.cmp_le(splat(sc.hi_sq));
                let clear = in_range & self.clear_lanes(ranges, lanes, d.c, d.s, wr, wh, w_sq);
                *g = pick(
                    d.ok & not(clear),
                    neg(d.c * pc + d.s * ps),
                    splat(f32::INFINITY),
                );
            }
        } else {
            for (g, d) in gap.iter_mut().zip(&cand[..slots]) {
                *g = pick(d.ok, neg(d.c * pc + d.s * ps), splat(f32::INFINITY));
            }
        }

        let mut out = Pass {
            joints: [splat(f32::NAN); 4],
            pitch: splat(0.0),
            found: splat(0.0),
        };
        let mut todo = live;
        for _ in 0..rounds {
            // Each lane's nearest untried candidate (the first of equals, as the scalar loop).
            let mut best_gap = splat(f32::INFINITY);
            let mut best_slot = splat(-1.0);
            let mut ec = splat(1.0);
            let mut es = splat(0.0);
            for (s, (g, d)) in gap[..slots].iter().zip(&cand[..slots]).enumerate() {
                let take = g.cmp_lt(best_gap);
                best_gap = pick(take, *g, best_gap);
                best_slot = pick(take, splat(s as f32), best_slot);
                ec = pick(take, d.c, ec);
                es = pick(take, d.s, es);
            }
            todo &= best_gap.cmp_lt(splat(f32::INFINITY));
            if todo.none() {
                break;
            }
            for (s, g) in gap[..slots].iter_mut().enumerate() {
                *g = pick(best_slot.cmp_eq(splat(s as f32)), splat(f32::INFINITY), *g);
            }
            let mut want = todo;
            for (n, &(nc, ns)) in sc.nudges.iter().enumerate() {
                let (c, s) = if n == 0 {
                    (ec, es)
                } else {
                    (
                        ec * splat(nc) - es * splat(ns),
                        es * splat(nc) + ec * splat(ns),
                    )
                };
                let (found, nudge, joints, phi) = self.try_pitch(sc, lanes, c, s);
                let done = want & found;
                for (o, j) in out.joints.iter_mut().zip(joints) {
                    *o = pick(done, j, *o);
                }
                out.pitch = pick(done, phi, out.pitch);
                out.found |= done;
                todo &= not(done);
                // The scalar loop's nudges: past the exact pitch only when it fell outside the
                // wrist's range or missed a limit by a hair; past a nudge, always.
                want = if n == 0 {
                    want & not(done) & nudge
                } else {
                    want & not(done)
                };
                if want.none() {
                    break;
                }
            }
        }
        out
    }

    /// `Solver::clearly_outside` per lane, for the branches `p` leaves open: the same
    /// construction in the same operations, so the same verdicts.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn clear_lanes(
        &self,
        ranges: &[(f32, f32, f32); 3],
        p: &Planes,
        c: V,
        s: V,
        wr: V,
        wh: V,
        w_sq: V,
    ) -> Mask {
        let one = splat(1.0);
        let c3 = clamp(
            (w_sq - splat(self.l1l2_sq)) * splat(self.inv_2l1l2),
            -1.0,
            1.0,
        );
        let s3 = ((one - c3) * (one + c3)).sqrt();
        let a = splat(self.l1) + splat(self.l2) * c3;
        let b = splat(self.l2) * s3;
        let inv = one / (w_sq * (a * a + b * b)).sqrt();
        let up2 = ((wr * a - wh * b) * inv, (wh * a + wr * b) * inv);
        let down2 = ((wr * a + wh * b) * inv, (wh * a - wr * b) * inv);
        let outside = |i: usize, (x, y): (V, V)| {
            let (cc, cs, below) = ranges[i];
            (x * splat(cc) + y * splat(cs)).cmp_lt(splat(below))
        };
        let mut clear = all_true();
        for (t2, t3) in [(up2, (c3, neg(s3))), (down2, (c3, s3))] {
            // θ4 = φ − θ2 − θ3: φ times the conjugate of θ2 + θ3.
            let t23 = (t2.0 * t3.0 - t2.1 * t3.1, t2.0 * t3.1 + t2.1 * t3.0);
            let t4 = (c * t23.0 + s * t23.1, s * t23.0 - c * t23.1);
            let front = outside(0, t2) | outside(1, t3) | outside(2, t4);
            // Reaching over: π − θ2, −θ3, −θ4.
            let over = outside(0, (neg(t2.0), t2.1))
                | outside(1, (t3.0, neg(t3.1)))
                | outside(2, (t4.0, neg(t4.1)));
            clear &= (not(p.front) | front) & (not(p.over) | over);
        }
        clear
    }

    /// One pitch `(cos φ, sin φ)` per lane tried, as one step of `nearest_candidate`'s loop:
    /// (found, worth nudging, the in-limit branch nearest home, φ).
    #[inline(always)]
    fn try_pitch(&self, sc: &SearchConstants, p: &Planes, c: V, s: V) -> (Mask, Mask, [V; 4], V) {
        let l3 = splat(self.l3);
        let wr = p.r - l3 * c;
        let wh = p.h - l3 * s;
        let w_sq = wr * wr + wh * wh;
        let in_range = splat(sc.lo_sq).cmp_le(w_sq) & w_sq.cmp_le(splat(sc.hi_sq));
        let phi = atan2(s, c);
        // `Solver::planar`.
        let c3 = clamp(
            (wr * wr + wh * wh - splat(self.l1l2_sq)) * splat(self.inv_2l1l2),
            -1.0,
            1.0,
        );
        let s3 = ((splat(1.0) - c3) * (splat(1.0) + c3)).sqrt();
        let mag = atan2(s3, c3);
        let line = atan2(wh, wr);
        let kk = atan2(splat(self.l2) * s3, splat(self.l1) + splat(self.l2) * c3);
        let up2 = line + kk;
        let down2 = line - kk;
        let up = [up2, neg(mag), phi - up2 + mag];
        let down = [down2, mag, phi - down2 - mag];
        let mut pick_j = [splat(f32::NAN); 4];
        let mut pick_d = splat(f32::INFINITY);
        let mut found = splat(0.0);
        let mut least_excess = splat(f32::INFINITY);
        for branch in Branch::ALL {
            let q = match branch.elbow {
                Elbow::Up => up,
                Elbow::Down => down,
            };
            let (raw, open) = match branch.reach {
                Reach::Front => ([p.yaw, q[0], q[1], q[2]], p.front),
                Reach::Over => (
                    [p.yaw + splat(PI), splat(PI) - q[0], neg(q[1]), neg(q[2])],
                    p.over,
                ),
            };
            // `Solver::branch_joints`, `in_limits`, `Joints::distance_squared`, `excess`.
            let wrapped = |i: usize| {
                let ci = splat(self.centres[i]);
                ci + wrap_angle(raw[i] - ci)
            };
            let j = [wrapped(0), wrapped(1), wrapped(2), wrapped(3)];
            let mut inside = open;
            for (i, j) in j.iter().enumerate() {
                inside = inside & j.cmp_ge(splat(self.lo[i])) & j.cmp_le(splat(self.hi[i]));
            }
            let home = sc.home;
            let d0 = wrap_angle(j[0] - splat(home[0]));
            let d1 = j[1] - splat(home[1]);
            let d2 = j[2] - splat(home[2]);
            let d3 = j[3] - splat(home[3]);
            let dj = d0 * d0 + d1 * d1 + d2 * d2 + d3 * d3;
            let take = inside & (not(found) | dj.cmp_lt(pick_d));
            found |= inside;
            pick_d = pick(take, dj, pick_d);
            for i in 0..4 {
                pick_j[i] = pick(take, j[i], pick_j[i]);
            }
            let mut e = splat(0.0);
            for (i, j) in j.iter().enumerate() {
                let (lo, hi) = sc.limits[i];
                let x = max_of(splat(lo) - *j, *j - splat(hi));
                let x = max0_keep(x);
                e = if i == 0 { x } else { e + x };
            }
            let outside = open & not(inside);
            least_excess = pick(outside & e.cmp_lt(least_excess), e, least_excess);
        }
        let nudge = not(in_range) | (not(found) & least_excess.cmp_le(splat(sc.nudge_excess)));
        (in_range & found, nudge, pick_j, phi)
    }
}

/// The pitch of `wrist_pair` from the elbow `e`: (target − E) / |v| turned back by dir(v), where
/// `ok` (the circles meet, v is usable) and it is a unit vector. (A function rather than a
/// closure: LLVM left the closure uninlined, compiled without the batch's AVX2.)
#[inline(always)]
fn wrist_dir(t: [V; 2], e: [V; 2], v2: V, vc: V, vs: V, ok: Mask) -> Dir {
    let tx = (t[0] - e[0]) / v2;
    let ty = (t[1] - e[1]) / v2;
    let c = tx * vc + ty * vs;
    let s = ty * vc - tx * vs;
    Dir {
        c,
        s,
        ok: ok & is_unit(c, s),
    }
}

/// Whether the angle `raw`, wrapped into the turn centred on `c0`, lies in [`lo`, `hi`].
#[inline(always)]
fn within(raw: V, c0: V, lo: V, hi: V) -> Mask {
    let b = c0 + wrap_angle(raw - c0);
    b.cmp_ge(lo) & b.cmp_le(hi)
}

/// `a.max(b)` of two finite values.
#[inline(always)]
fn max_of(a: V, b: V) -> V {
    pick(b.cmp_gt(a), b, a)
}

/// `x.max(0.0)` of a finite value.
#[inline(always)]
fn max0_keep(x: V) -> V {
    pick(x.cmp_gt(splat(0.0)), x, splat(0.0))
}
