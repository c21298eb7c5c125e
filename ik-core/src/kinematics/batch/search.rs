//! The exact in-limit pitch search of [`Solver::solve_columns`], eight targets at a time.
//!
//! Why: with auto pitch about a sixth of random reachable targets (17.8 % on the paper arm) have no
//! branch within the limits at the reaching pitch nearest the preference. The scalar solver then
//! builds the pitches at which some limit is exactly active (`kinematics/pitch.rs`) and tries them
//! nearest the preference first. Handed one by one to the scalar solver, those targets cost the
//! batch more than all the others together; here the same search runs over [`LANES`] such targets
//! in structure-of-arrays form, so the compiler vectorises it like the lane kernel.
//!
//! It is the scalar search, step for step: the same candidate pitches in the same order (the
//! per-entry constructions of `pitch.rs`, kept in fixed slots where the scalar list is compacted;
//! the first nearest among equals wins in both), the same nudges, the same wrist-range test, the
//! same joints and limit check, the same nearest-branch rule and the same give-up rule after an
//! exact boundary pitch misses. Each round every lane takes its own next evaluation. A lane whose
//! search would leave the first pass (no boundary pitch of the limits themselves leaves a pose
//! within them, or the pose found lies further out than the boundary's rounding allowance, so the
//! scalar solver tries the widened limits too) or would need more than [`MAX_ROUNDS`] evaluations
//! is not settled here: the caller hands it to the scalar solver, which then returns what it always
//! did. So the batch stays bit-identical to `solve`. On the paper arm the search settles in two
//! evaluations for 92 % of these targets, three for the rest.

use super::{KernelConstants, LANES, pick};
use crate::kinematics::inverse::{
    BOUNDARY_ROUNDING, NUDGE_EXCESS, NUDGES, PlanarPair, Plane, Solver,
};
use crate::kinematics::pitch::{Dir, LimitGeometry, MAX_CANDIDATES, PlanarTarget};
use crate::math::{atan2, sqrt};

/// Evaluations a lane may take before it is handed to the scalar solver.
pub(super) const MAX_ROUNDS: usize = 12;

/// What the search settled: per lane the joints, and whether they are the scalar solver's answer.
pub(super) struct Settled {
    pub joints: [[f32; LANES]; 4],
    pub settled: [bool; LANES],
}

/// Candidate pitches of the lanes in slots (slot-major): direction and distance from the
/// preference (∞ for a slot without a pitch, or one already tried).
struct Slots {
    c: [[f32; LANES]; MAX_CANDIDATES],
    s: [[f32; LANES]; MAX_CANDIDATES],
    gap: [[f32; LANES]; MAX_CANDIDATES],
    len: usize,
}

impl Slots {
    /// Stores the pair of pitches one construction gives per lane in the next two slots.
    #[inline(always)]
    fn put(&mut self, k: &KernelConstants, lane: impl Fn(usize) -> [(Dir, bool); 2]) {
        let i = self.len;
        for l in 0..LANES {
            for (half, (d, ok)) in lane(l).into_iter().enumerate() {
                self.c[i + half][l] = d.c;
                self.s[i + half][l] = d.s;
                // Nearer the preference means a larger cos(φ − preferred), as the scalar ranks.
                self.gap[i + half][l] =
                    pick(ok, -(d.c * k.cos_pitch + d.s * k.sin_pitch), f32::INFINITY);
            }
        }
        self.len += 2;
    }
}

/// `exact` nudged by nudge `n` (its index in `NUDGES`, as `f32` so that the lanes stay in float
/// registers) as the scalar search does it: nudge 0 is `exact` itself, not a rotation by (1, 0),
/// which could flip the sign of a zero. The rotation is chosen by selects, not a table look-up.
#[inline(always)]
fn nudged(exact: Dir, n: f32) -> Dir {
    let (mut nc, mut ns) = NUDGES[0];
    for (i, &(c, s)) in NUDGES.iter().enumerate().skip(1) {
        nc = pick(n == i as f32, c, nc);
        ns = pick(n == i as f32, s, ns);
    }
    let rotated = Dir {
        c: exact.c * nc - exact.s * ns,
        s: exact.s * nc + exact.c * ns,
    };
    Dir {
        c: pick(n == 0.0, exact.c, rotated.c),
        s: pick(n == 0.0, exact.s, rotated.s),
    }
}

impl Solver {
    /// The first pass of the scalar `constrained` search from the home pose for the lanes' targets
    /// `(x, y, z)`, which the lane kernel found reachable, off the base axis and with no branch
    /// within the limits at the reaching pitch.
    #[inline(never)]
    pub(super) fn search_lanes(
        &self,
        k: &KernelConstants,
        g: &LimitGeometry,
        x: &[f32; LANES],
        y: &[f32; LANES],
        z: &[f32; LANES],
    ) -> Settled {
        // The target in its plane, on the lane kernel's (and so `plane`'s) arithmetic.
        let mut yaw = [0.0f32; LANES];
        let mut r = [0.0f32; LANES];
        let mut h = [0.0f32; LANES];
        let mut dist = [1.0f32; LANES];
        for l in 0..LANES {
            r[l] = sqrt(x[l] * x[l] + y[l] * y[l]);
            yaw[l] = atan2(y[l], x[l]);
            h[l] = z[l] - self.arm().base_height;
            dist[l] = sqrt(r[l] * r[l] + h[l] * h[l]);
        }
        let target = |l: usize| PlanarTarget::new(self.l3, r[l], h[l], dist[l]);
        // The base angle does not depend on the pitch: front and reaching over are open or not.
        let mut active = [false; LANES];
        for l in 0..LANES {
            let [f, o] = self.base_angles(yaw[l]);
            active[l] = (f >= k.lo[0]) & (f <= k.hi[0]) | (o >= k.lo[0]) & (o <= k.hi[0]);
        }
        let mut slots = Slots {
            c: [[0.0; LANES]; MAX_CANDIDATES],
            s: [[0.0; LANES]; MAX_CANDIDATES],
            gap: [[f32::INFINITY; LANES]; MAX_CANDIDATES],
            len: 0,
        };
        for &w_sq in &g.w_sq[..g.w_sq_len] {
            slots.put(k, |l| target(l).reach_pair(w_sq));
        }
        for &e in &g.elbows[..g.elbows_len] {
            slots.put(k, |l| target(l).shoulder_pair(g, self.l3, e));
        }
        for &v in &g.wrist_v[..g.wrist_v_len] {
            slots.put(k, |l| target(l).wrist_pair(g, v));
        }
        let mut out = Settled {
            joints: [[f32::NAN; LANES]; 4],
            settled: [false; LANES],
        };
        // Per lane: the candidate being tried, the nudges of it left to evaluate (bit n: nudge n
        // puts the wrist within the elbow's range), the one evaluated next, and whether the lane
        // must pick its next candidate.
        let mut exact_c = [1.0f32; LANES];
        let mut exact_s = [0.0f32; LANES];
        let mut left = [0u32; LANES];
        let mut step = [0.0f32; LANES];
        let mut fresh = [true; LANES];
        for _ in 0..MAX_ROUNDS {
            self.next_candidates(
                k,
                &mut slots,
                &mut active,
                &mut fresh,
                &r,
                &h,
                |l, taken, d, w| {
                    exact_c[l] = pick(taken, d.c, exact_c[l]);
                    exact_s[l] = pick(taken, d.s, exact_s[l]);
                    left[l] = pick_u32(taken, w, left[l]);
                    step[l] = pick(taken, w.trailing_zeros() as f32, step[l]);
                },
            );
            if !active.iter().any(|&a| a) {
                break;
            }
            // One evaluation per lane: the joints of every branch at the nudged pitch.
            let mut best = [[0.0f32; LANES]; 4];
            let mut best_d = [f32::INFINITY; LANES];
            let mut least = [f32::INFINITY; LANES];
            for l in 0..LANES {
                let d = nudged(
                    Dir {
                        c: exact_c[l],
                        s: exact_s[l],
                    },
                    step[l],
                );
                let phi = atan2(d.s, d.c);
                let plane = Plane {
                    yaw: yaw[l],
                    r: r[l],
                    h: h[l],
                    dist: dist[l],
                    cos_hi: 0.0,
                    cos_lo: 0.0,
                };
                let pair = self.planar(&plane, phi, d.s, d.c);
                // Recomputed rather than loaded, so that the loop holds floats only.
                let [f, o] = self.base_angles(yaw[l]);
                let open = [
                    (f >= k.lo[0]) & (f <= k.hi[0]),
                    (o >= k.lo[0]) & (o <= k.hi[0]),
                ];
                let (j, bd, le) = self.nearest_branch(k, yaw[l], &pair, open);
                for q in 0..4 {
                    best[q][l] = j[q];
                }
                best_d[l] = bd;
                least[l] = le;
            }
            for l in 0..LANES {
                let found = active[l] & best_d[l].is_finite();
                let j = [best[0][l], best[1][l], best[2][l], best[3][l]];
                // Found, and on the limits to rounding: the scalar solver's answer. Further out it
                // would try the widened limits as well: left to it.
                let on_limits = self.excess_of(&j) <= BOUNDARY_ROUNDING;
                out.settled[l] |= found & on_limits;
                for (q, &v) in j.iter().enumerate() {
                    out.joints[q][l] = pick(found, v, out.joints[q][l]);
                }
                // An exact boundary pitch that misses by more than the nudges can mend ends this
                // candidate; otherwise the next nudge within range, or the next candidate.
                let give_up = (step[l] == 0.0) & (least[l] > NUDGE_EXCESS);
                let rest = left[l] & !(1u32 << step[l] as u32);
                let next = pick_u32(give_up, 0, rest);
                left[l] = pick_u32(active[l], next, left[l]);
                fresh[l] = active[l] & (next == 0);
                step[l] = pick(next == 0, 0.0, next.trailing_zeros() as f32);
                active[l] &= !found;
            }
        }
        out
    }

    /// For each active lane that needs one, the nearest untried candidate whose nudges put the wrist
    /// within the elbow's range (the scalar search passes over the others without an evaluation),
    /// given to `take(lane, whether taken, pitch, in-range nudges)` (every lane is called, so the
    /// loop stays branch-free). A lane with none left is no longer active.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn next_candidates(
        &self,
        k: &KernelConstants,
        slots: &mut Slots,
        active: &mut [bool; LANES],
        fresh: &mut [bool; LANES],
        r: &[f32; LANES],
        h: &[f32; LANES],
        mut take: impl FnMut(usize, bool, Dir, u32),
    ) {
        // One candidate a pass; the pass after the last finds none left.
        for _ in 0..=slots.len {
            let mut want = [false; LANES];
            for l in 0..LANES {
                want[l] = active[l] & fresh[l];
            }
            if !want.iter().any(|&w| w) {
                return;
            }
            // Nearest untried slot; the first of equals, as the scalar loop's strict `<`.
            // Slot indices as floats, so that the selects stay in float registers.
            let mut at = [0.0f32; LANES];
            let mut gap = slots.gap[0];
            for (i, row) in slots.gap.iter().enumerate().take(slots.len).skip(1) {
                for l in 0..LANES {
                    let nearer = row[l] < gap[l];
                    gap[l] = pick(nearer, row[l], gap[l]);
                    at[l] = pick(nearer, i as f32, at[l]);
                }
            }
            // Lanes that want none match no slot.
            for l in 0..LANES {
                at[l] = pick(want[l], at[l], -1.0);
            }
            let mut c = [1.0f32; LANES];
            let mut s = [0.0f32; LANES];
            for i in 0..slots.len {
                for l in 0..LANES {
                    let here = at[l] == i as f32;
                    c[l] = pick(here, slots.c[i][l], c[l]);
                    s[l] = pick(here, slots.s[i][l], s[l]);
                    slots.gap[i][l] = pick(here, f32::INFINITY, slots.gap[i][l]);
                }
            }
            for l in 0..LANES {
                // None left untried: the scalar search would go on to the widened limits.
                let exhausted = want[l] & !gap[l].is_finite();
                active[l] &= !exhausted;
                let d = Dir { c: c[l], s: s[l] };
                let mut in_range = 0u32;
                for n in 0..NUDGES.len() as u32 {
                    let dn = nudged(d, n as f32);
                    let wr = r[l] - self.l3 * dn.c;
                    let wh = h[l] - self.l3 * dn.s;
                    let w_sq = wr * wr + wh * wh;
                    let ok = (k.w_lo_sq <= w_sq) & (w_sq <= k.w_hi_sq);
                    in_range |= (ok as u32) << n;
                }
                let taken = want[l] & !exhausted & (in_range != 0);
                fresh[l] = want[l] & !exhausted & (in_range == 0) | (fresh[l] & !want[l]);
                take(l, taken, d, in_range);
            }
        }
    }

    /// Of the branches at one pitch (`open`: front, reaching over), the pose within the limits
    /// nearest home as the scalar solver picks it (NaN when none), its squared distance (∞ when
    /// none), and the least excess over the limits of the open branches that break them.
    #[inline(always)]
    pub(super) fn nearest_branch(
        &self,
        k: &KernelConstants,
        yaw: f32,
        pair: &PlanarPair,
        open: [bool; 2],
    ) -> ([f32; 4], f32, f32) {
        let mut best = [f32::NAN; 4];
        let mut best_d = f32::INFINITY;
        let mut least = f32::INFINITY;
        for (i, c) in self.branch_poses(yaw, pair).iter().enumerate() {
            let inside = (c[0] >= k.lo[0])
                & (c[0] <= k.hi[0])
                & (c[1] >= k.lo[1])
                & (c[1] <= k.hi[1])
                & (c[2] >= k.lo[2])
                & (c[2] <= k.hi[2])
                & (c[3] >= k.lo[3])
                & (c[3] <= k.hi[3]);
            let d0 = crate::math::wrap_angle(c[0] - k.home[0]);
            let d1 = c[1] - k.home[1];
            let d2 = c[2] - k.home[2];
            let d3 = c[3] - k.home[3];
            let d = d0 * d0 + d1 * d1 + d2 * d2 + d3 * d3;
            let is_open = open[i / 2];
            let take = is_open & inside & (d < best_d);
            best_d = pick(take, d, best_d);
            for q in 0..4 {
                best[q] = pick(take, c[q], best[q]);
            }
            let e = self.excess_of(c);
            least = pick(is_open & !inside, least.min(e), least);
        }
        (best, best_d, least)
    }

    /// `Solver::excess` on an array: total excess over the limits (rad).
    #[inline(always)]
    fn excess_of(&self, j: &[f32; 4]) -> f32 {
        let l = &self.arm().limits;
        l[0].excess(j[0]) + l[1].excess(j[1]) + l[2].excess(j[2]) + l[3].excess(j[3])
    }
}

/// [`pick`] for lane integers.
#[inline(always)]
fn pick_u32(c: bool, a: u32, b: u32) -> u32 {
    if c { a } else { b }
}
