//! The exact in-limit pitch search (`Solver::constrained`, see [`crate::kinematics::pitch`]) over
//! [`LANES`] targets at once, for the batch's targets whose reaching pitch breaks a limit.
//!
//! The scalar search builds every boundary pitch, then tries them nearest-first and stops at the
//! first that leaves some branch within every limit. Here every lane takes, round by round, its
//! own nearest untried candidate, and all lanes try theirs together in one vector: the same
//! constructions, the same order of candidates and nudges per lane, the same IEEE operations in
//! the same order (`math/lanes.rs`), so the same bits as `solve_near`.
//!
//! First every candidate that cannot hold a pose is struck off: one in range yet clearly outside
//! the limits on every open branch (`Solver::clearly_outside`, here per lane), which the scalar
//! search tries, finds wanting and does not nudge; and one whose wrist is further out of range
//! than any nudge moves it (the scalar search's `beyond`). The order of the rest is unchanged.
//! Then, after [`ROUNDS`] rounds, a lane that found its pose on the limits is settled; a lane the
//! pass has nothing left for (every candidate tried or struck off, and no out-of-range one whose
//! nudges would reach a pose: `any_left`) waits for the second pass, over the widened limits,
//! which runs on [`LANES`] such targets at once and whose pose — or none — is `constrained`'s
//! answer; the lanes still searching go to the scalar search.
//!
//! Measured with callgrind (issue 17; `ik_count`, instructions a target on random reachable ones
//! / a point of the 46³ grid over the workspace box / a point of the page bench's 100³ over the
//! cube of the reach): before the strike-off, two rounds settled nearly every lane, 266 / 374
//! (one round settled almost nothing, the nearest candidate being usually the reaching pitch that
//! has just failed). With the clearly outside ones struck off one round did, 254 / 368 / 541
//! (two 254 / 385, three 254 / 404), but a lane with no in-limit pose at all still went to the
//! scalar search, which tries every candidate of both passes: on the page's cube 7.9 % of the
//! points, 2.2 % on the box grid. Settling those here (and striking off the far-out candidates):
//! 258 / 286 / 358. With the second pass on lanes of its own rather than beside the first's (where
//! it ran for nearly every block) and the blocks wholly out of reach passed by before the kernel:
//! 262 / 228 / 308.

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

/// Rounds of candidates the lanes try together per pass before the lanes still searching are
/// handed to the scalar search: with the candidates that cannot hold struck off, a lane that
/// finds its pose nearly always finds it in the first.
const ROUNDS: usize = 1;

/// What a pass of the search found, per lane: the joints (rad) where `found`; `unsettled` lanes
/// are for the scalar search, `retry` lanes for the second pass; the rest have no pose.
pub(super) struct Found {
    pub joints: [[f32; LANES]; 4],
    pub found: [bool; LANES],
    pub unsettled: [bool; LANES],
    pub retry: [bool; LANES],
}

/// One pass's answer per lane: the pose and its pitch.
struct Pass {
    joints: [V; 4],
    pitch: V,
    found: Mask,
    /// Lanes not found with no candidate left to try: the pass has nothing for them.
    exhausted: Mask,
}

impl Pass {
    /// A pass that has not run: nothing found, nothing ruled out.
    fn empty() -> Self {
        Self {
            joints: [splat(f32::NAN); 4],
            pitch: splat(0.0),
            found: splat(0.0),
            exhausted: splat(0.0),
        }
    }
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

/// The wrist centre (`wr`, `wh`) at the pitch (`c`, `s`) and its distance squared from the
/// shoulder, as `nearest_candidate` computes them.
#[inline(always)]
fn wrist(p: &Planes, l3: V, c: V, s: V) -> (V, V, V) {
    let wr = p.r - l3 * c;
    let wh = p.h - l3 * s;
    (wr, wh, wr * wr + wh * wh)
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
    /// One pass of `constrained(plane, preferred, home, None)` for each lane of `p`: targets the
    /// lane kernel found geometric, plain and with auto pitch, yet with no branch within the
    /// limits at the reaching pitch. The first pass (`second` false) searches over the limits
    /// themselves and settles a pose on them; a lane it has nothing for is `retry`, for the
    /// second pass, over the widened limits, whose pose — or none — is `constrained`'s answer.
    /// Anything else (more candidates to try, a first pose within the slack only) is left to the
    /// scalar search, which the rounds so far would only have repeated.
    ///
    /// The second pass runs on lanes of its own, gathered from many first passes: a third of
    /// the lanes searched over the page's cube have no pose, and in one block with the rest, the
    /// second pass ran for nearly every block (callgrind, issue 17: 318 → 268 instructions a
    /// point on the cube). Out of line in wasm, so the pass is compiled once for its two callers
    /// (the page's wasm is counted in bytes). Unoptimised, its four inlined copies (two callers
    /// in each of the batch's two builds) overflow a test thread's 2 MB stack, so the tests'
    /// profile builds ik-core at `opt-level = 1` (the workspace's `Cargo.toml`).
    #[cfg_attr(all(feature = "std", target_arch = "x86_64"), inline(always))]
    pub(super) fn search_lanes(&self, k: &KernelConstants, p: &Pending, second: bool) -> Found {
        let mut out = Found {
            joints: [[f32::NAN; LANES]; 4],
            found: [false; LANES],
            unsettled: [false; LANES],
            retry: [false; LANES],
        };
        let lanes = self.search_planes(p);
        let live = lanes.front | lanes.over;
        if live.none() {
            return out;
        }
        let sc = self.search_constants();
        let g = if second {
            self.slack_geometry()
        } else {
            self.limit_geometry()
        };
        let pass = self.search_pass(k, &sc, &lanes, g, live, ROUNDS);
        out.joints = pass.joints.map(V::to_array);
        out.found = bools(pass.found);
        let live = bools(live);
        let exhausted = bools(pass.exhausted);
        for l in 0..LANES {
            if !live[l] {
                continue;
            }
            if second {
                out.unsettled[l] = !out.found[l] && !exhausted[l];
                continue;
            }
            let j = &out.joints;
            if out.found[l] && self.on_limits(&Joints::new(j[0][l], j[1][l], j[2][l], j[3][l])) {
                continue;
            }
            out.found[l] = false;
            out.retry[l] = exhausted[l];
            out.unsettled[l] = !exhausted[l];
        }
        out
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
        let l3 = splat(self.l3);
        let ranges = self.clear_ranges();
        let (lo_sq, hi_sq) = (splat(sc.lo_sq), splat(sc.hi_sq));
        // A candidate in range yet clearly outside the limits on every open branch
        // (`Solver::clearly_outside`) would be tried, found wanting and not nudged: it is passed
        // by here, so the rounds go to candidates that may hold. (In the loop that ranks them: as
        // a loop of its own, 276 instructions a target instead of 254.)
        let shift = splat(sc.nudge_shift);
        let beyond = splat(2.0) * (splat(2.0) * (lanes.dist + l3) * shift + shift * shift);
        let (far_lo, far_hi) = (lo_sq - beyond, hi_sq + beyond);
        for (g, d) in gap.iter_mut().zip(&cand[..slots]) {
            let (wr, wh, w_sq) = wrist(lanes, l3, d.c, d.s);
            let in_range = lo_sq.cmp_le(w_sq) & w_sq.cmp_le(hi_sq);
            let clear = in_range & self.clear_lanes(ranges, lanes, d.c, d.s, wr, wh, w_sq);
            let near = far_lo.cmp_le(w_sq) & w_sq.cmp_le(far_hi);
            *g = pick(
                d.ok & near & not(clear),
                neg(d.c * pc + d.s * ps),
                splat(f32::INFINITY),
            );
        }

        let mut out = Pass::empty();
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
        let open = live & not(out.found);
        if !open.none() {
            out.exhausted = open & not(self.any_left(sc, lanes, &cand[..slots], &gap[..slots]));
        }
        out
    }

    /// Per lane, whether some candidate not yet tried may still hold a pose: one the scalar search
    /// would try in full (in range, not clearly outside), or one out of range whose nudges it
    /// would try and one of them is. A candidate out of range by more than any nudge moves the
    /// wrist (the scalar search's `beyond`) holds nothing.
    #[inline(always)]
    fn any_left(&self, sc: &SearchConstants, lanes: &Planes, cand: &[Dir], gap: &[V]) -> Mask {
        let l3 = splat(self.l3);
        let ranges = self.clear_ranges();
        let (lo_sq, hi_sq) = (splat(sc.lo_sq), splat(sc.hi_sq));
        let mut left = splat(0.0);
        for (d, g) in cand.iter().zip(gap) {
            let untried = g.cmp_lt(splat(f32::INFINITY));
            let (_, _, w_sq) = wrist(lanes, l3, d.c, d.s);
            let in_range = lo_sq.cmp_le(w_sq) & w_sq.cmp_le(hi_sq);
            // Untried and in range: not clearly outside (else struck off), so tried in full.
            left |= untried & in_range;
            // Untried and out of range: near enough that a nudge may bring the wrist in (the
            // ranking struck off the rest).
            let near = untried & not(in_range);
            if near.none() {
                continue;
            }
            for &(nc, ns) in &sc.nudges[1..] {
                let (c, s) = (
                    d.c * splat(nc) - d.s * splat(ns),
                    d.s * splat(nc) + d.c * splat(ns),
                );
                let (wr, wh, w_sq) = wrist(lanes, l3, c, s);
                let in_range = lo_sq.cmp_le(w_sq) & w_sq.cmp_le(hi_sq);
                let clear = self.clear_lanes(ranges, lanes, c, s, wr, wh, w_sq);
                left |= near & in_range & not(clear);
            }
        }
        left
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

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::super::LANE_SEARCH;
    use super::*;
    use crate::Arm;
    use crate::kinematics::target::PitchPolicy;

    /// What the lanes settled on the page bench's cube of the reach, checked lane by lane.
    #[derive(Debug, Default)]
    struct Settled {
        found: usize,
        none: usize,
        left_to_scalar: usize,
        /// Lanes the first pass had nothing for, for the second.
        retried: usize,
    }

    /// Runs a pass of the search on `p` and checks every lane it settles against the scalar
    /// search; the first pass's lanes for the second join `retry`, which runs when full.
    fn check(
        solver: &Solver,
        k: &KernelConstants,
        p: &Pending,
        retry: Option<&mut Pending>,
        tally: &mut Settled,
    ) {
        let home = solver.arm().home.joints;
        let second = retry.is_none();
        let got = solver.search_lanes(k, p, second);
        let mut retry = retry;
        for l in 0..p.len {
            if got.unsettled[l] {
                tally.left_to_scalar += 1;
                continue;
            }
            if got.retry[l] {
                assert!(!second, "the second pass retries nothing");
                let r = retry.as_deref_mut().unwrap();
                tally.retried += 1;
                if r.push(p.index[l], p.x[l], p.y[l], p.z[l]) {
                    check(solver, k, r, None, tally);
                    r.len = 0;
                }
                continue;
            }
            let want = solver
                .plane(p.x[l], p.y[l], p.z[l], home.base)
                .ok()
                .and_then(|plane| solver.constrained(&plane, k.preferred, &home, None));
            let at = (p.x[l], p.y[l], p.z[l]);
            match want {
                Some(s) => {
                    assert!(
                        got.found[l],
                        "{at:?}: the lanes found nothing, the scalar {s:?}"
                    );
                    for (q, want) in s.joints.to_array().into_iter().enumerate() {
                        assert_eq!(
                            got.joints[q][l].to_bits(),
                            want.to_bits(),
                            "{at:?} joint {q}"
                        );
                    }
                    tally.found += 1;
                }
                None => {
                    assert!(
                        !got.found[l],
                        "{at:?}: the lanes found a pose, the scalar none"
                    );
                    tally.none += 1;
                }
            }
        }
    }

    /// A candidate whose wrist is out of range by a hair is still open when a nudge brings the
    /// wrist in at a pose within the limits (the scalar search tries the nudges of an
    /// out-of-range candidate), and closed once tried.
    #[test]
    fn a_candidate_out_of_range_by_a_hair_is_left_for_its_nudges() {
        let arm = Arm::paper();
        let solver = Solver::new(&arm);
        let sc = solver.search_constants();
        let (l1, l2, l3) = (solver.l1, solver.l2, solver.l3);
        // The arm outstretched at 45° with the hand turned 30° further: the wrist at L1 + L2,
        // the top of its range, in limits on the elbow-up and elbow-down branches alike.
        let (shoulder, pitch) = (crate::math::deg(45.0), crate::math::deg(75.0));
        let w = l1 + l2;
        let (r, h) = (
            w * shoulder.cos() + l3 * pitch.cos(),
            w * shoulder.sin() + l3 * pitch.sin(),
        );
        let mut p = Pending::new();
        while !p.push(0, r, 0.0, h + arm.base_height) {}
        let lanes = solver.search_planes(&p);
        let dir = |phi: f32| Dir {
            c: splat(phi.cos()),
            s: splat(phi.sin()),
            ok: all_true(),
        };
        let wrist_sq = |d: &Dir| {
            let (_, _, w_sq) = wrist(&lanes, splat(l3), d.c, d.s);
            w_sq.to_array()[0]
        };
        // Turned 7e-5 rad away from the target's direction the wrist is out of range; the
        // nudge of −1e-4 rad brings it back in.
        let out = dir(pitch + 7e-5);
        let back = dir(pitch + 7e-5 - 1e-4);
        assert!(
            wrist_sq(&out) > sc.hi_sq,
            "{} ≤ {}",
            wrist_sq(&out),
            sc.hi_sq
        );
        assert!(
            wrist_sq(&back) < sc.hi_sq,
            "{} ≥ {}",
            wrist_sq(&back),
            sc.hi_sq
        );
        let untried = [splat(-0.5)];
        let left = bools(solver.any_left(&sc, &lanes, &[out], &untried));
        assert_eq!(left, [true; LANES], "the nudge holds a pose in limits");
        let tried = [splat(f32::INFINITY)];
        let left = bools(solver.any_left(&sc, &lanes, &[out], &tried));
        assert_eq!(left, [false; LANES], "tried already");
        // Far out of the limits (the wrist range's own boundary, the hand folded back): the nudges
        // bring the wrist in range but every branch is clearly outside.
        let folded = dir(pitch + 7e-5 - crate::math::PI);
        let left = bools(solver.any_left(&sc, &lanes, &[folded], &untried));
        assert_eq!(left, [false; LANES], "{}", wrist_sq(&folded));
    }

    /// The lanes settle a target with no in-limit pose at all themselves (every candidate of both
    /// passes tried or ruled out, the rest as the scalar search would), and every target they
    /// settle, with a pose or without, gets the scalar search's answer bit for bit.
    #[test]
    fn the_lanes_settle_what_the_scalar_search_would() {
        let arm = Arm::paper();
        let solver = Solver::new(&arm);
        let k = solver.kernel_constants(PitchPolicy::auto());
        let n = 36;
        let reach = arm.max_reach();
        let at = |i: usize| -reach + 2.0 * reach * i as f32 / (n - 1) as f32;
        let mut pending = Pending::new();
        let mut retry = Pending::new();
        let mut tally = Settled::default();
        for i in 0..n * n * n {
            let (x, y, z) = (at(i % n), at(i / n % n), arm.base_height + at(i / (n * n)));
            if solver.lane::<false>(&k, x, y, z).verdict == LANE_SEARCH && pending.push(i, x, y, z)
            {
                check(&solver, &k, &pending, Some(&mut retry), &mut tally);
                pending.len = 0;
            }
        }
        if pending.len > 0 {
            pending.pad();
            check(&solver, &k, &pending, Some(&mut retry), &mut tally);
        }
        if retry.len > 0 {
            retry.pad();
            check(&solver, &k, &retry, None, &mut tally);
        }
        std::eprintln!("{tally:?}");
        assert!(tally.found > 1000, "{tally:?}");
        // Most of the lanes with no pose were the second pass's.
        assert!(2 * tally.retried > tally.none, "{tally:?}");
        // Without the proof of no pose every one of these went to the scalar search.
        assert!(tally.none > 5 * tally.left_to_scalar, "{tally:?}");
    }
}
