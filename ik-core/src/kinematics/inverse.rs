//! Exact closed-form inverse kinematics, every branch, with the pitch policy and joint limits.
//!
//! The method, in the arm's vertical plane (r outward from the base axis, h up from the shoulder):
//!
//! 1. θ1 = atan2(y, x) and r = √(x² + y²) — the paper's (1) and (2).
//! 2. With tool pitch φ, the wrist centre is w = (r − L3 cos φ, h − L3 sin φ). The paper's (3)–(7)
//!    put the *target* at the end of the L1–L2 triangle; the exact method puts the wrist there.
//! 3. Law of cosines on |w|: cos θ3 = (|w|² − L1² − L2²) / (2 L1 L2) — the paper's (4), written for
//!    the relative elbow angle (θ3 = 0 straight) instead of the interior angle (π − θ3).
//! 4. θ2 = atan2(w_h, w_r) ∓ atan2(L2 sin|θ3|, L1 + L2 cos θ3) — the paper's (5)–(7): α1 is the
//!    wrist line's elevation, α2 the triangle's angle at the shoulder.
//! 5. θ4 = φ − θ2 − θ3 — the paper's (8)–(9) with its undefined `c` and offset β2 replaced by the
//!    pitch condition.
//!
//! Pitch is free (four joints, three coordinates). The pitches that reach are those that keep |w|
//! between the elbow's folded and stretched lengths; with P = |(r, h)| and ψ its direction,
//! |w|² = P² + L3² − 2 L3 P cos(φ − ψ), so they form the closed intervals δ_lo ≤ |φ − ψ| ≤ δ_hi
//! (computed by one `acos` each). Auto pitch takes the point of those intervals nearest the preferred
//! pitch; when that pose breaks a joint limit, the in-limit pitch nearest the preference is found
//! exactly among the closed-form pitches at which some limit is active (`kinematics/pitch.rs`).

use core::cell::OnceCell;

use crate::arm::{Arm, LIMIT_SLACK};
use crate::error::IkError;
use crate::joints::{Joint, Joints};
use crate::kinematics::pitch::{Candidates, Dir, LimitGeometry, MAX_CANDIDATES};
use crate::kinematics::target::{
    Branch, Candidate, Elbow, PitchPolicy, Reach, Solution, Solutions, Target,
};
use crate::math::{PI, atan2, norm2, sin_cos, sqrt, wrap_angle};

/// Below this horizontal distance (cm) from the base axis the base yaw is undefined and the
/// previous yaw is kept.
pub(crate) const AXIS_EPS_CM: f32 = 1e-4;
/// Relative slack on the reach bounds, so targets exactly on the envelope (the upright pose) solve.
pub(crate) const REACH_SLACK: f32 = 1e-6;

/// The most any of [`NUDGES`] turns a direction, bounded by |1 − cos| + |sin|.
const NUDGE_TURN: f32 = {
    let mut most = 0.0f32;
    let mut i = 0;
    while i < NUDGES.len() {
        let (c, s) = NUDGES[i];
        let turn = (1.0 - c).abs() + s.abs();
        if turn > most {
            most = turn;
        }
        i += 1;
    }
    most
};

/// A limit-boundary pitch that misses its limit by at most this much (rad) is retried nudged.
const NUDGE_EXCESS: f32 = 2e-3;
/// (cos, sin) of the nudges tried after the exact boundary pitch: ±1e-4 rad, then ±1e-3 rad
/// (cos 1e-4 rounds to 1 in f32).
const NUDGES: [(f32, f32); 5] = [
    (1.0, 0.0),
    (1.0, 1e-4),
    (1.0, -1e-4),
    (0.999_999_5, 1e-3),
    (0.999_999_5, -1e-3),
];

/// How far past a limit (rad, summed over the joints) a pose built exactly on a limit boundary
/// may land from rounding and still count as on it; a candidate further out is in limits only
/// within [`LIMIT_SLACK`], and auto pitch then also tries the boundaries of the widened limits.
const BOUNDARY_ROUNDING: f32 = 1e-4;

/// How far (rad) past its joint's range a pose must be for the search to pass its pitch by untried
/// (`Solver::clearly_outside`): beyond what the exact test still accepts ([`LIMIT_SLACK`]) or
/// retries nudged ([`NUDGE_EXCESS`], 2e-3 rad) by 3e-3 rad, a thousand times the rounding of
/// either test.
const CLEAR_MARGIN: f32 = 5e-3;

/// How far (rad) the second pass widens each limit: 0.99 of [`LIMIT_SLACK`] (see
/// [`super::pitch`]).
const SLACK_WIDENING: f32 = 0.99 * LIMIT_SLACK;

/// The scalar search's constants, for the batch's search over lanes
/// (`kinematics/batch/search.rs`), which must use them exactly as `nearest_candidate` does.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SearchConstants {
    /// [`NUDGES`].
    pub nudges: [(f32, f32); 5],
    /// [`NUDGE_EXCESS`].
    pub nudge_excess: f32,
    /// How far (cm) a nudge moves the wrist at most: L3 · [`NUDGE_TURN`].
    pub nudge_shift: f32,
    /// The wrist distances squared a boundary pitch must keep, with their relative slack.
    pub lo_sq: f32,
    pub hi_sq: f32,
    /// The home pose (the batch solves from it).
    pub home: [f32; 4],
    /// Each active joint's (min, max), for the excess.
    pub limits: [(f32, f32); 4],
}

/// Constants of one arm, precomputed for many solves. `Arm::solve` builds one per call; hot loops
/// (batches, the workspace map) build it once.
#[derive(Clone, Debug)]
pub struct Solver {
    pub(crate) arm: Arm,
    pub(crate) l1: f32,
    pub(crate) l2: f32,
    pub(crate) l3: f32,
    /// Longest wrist distance from the shoulder the elbow range allows (cm).
    pub(crate) w_max: f32,
    /// Shortest wrist distance from the shoulder the elbow range allows (cm).
    pub(crate) w_min: f32,
    pub(crate) l1l2_sq: f32,
    pub(crate) inv_2l1l2: f32,
    /// Built on first need: only targets whose preferred pitch breaks a limit use it.
    limit_geometry: OnceCell<LimitGeometry>,
    /// The same for the limits widened by [`SLACK_WIDENING`]: targets in limits only within the
    /// slack (see [`super::pitch`]).
    slack_geometry: OnceCell<LimitGeometry>,
    /// Middle of each active joint's range (rad).
    pub(crate) centres: [f32; 4],
    /// Each active joint's range widened by [`LIMIT_SLACK`]: what [`crate::JointLimit::contains`]
    /// accepts, computed once.
    pub(crate) lo: [f32; 4],
    pub(crate) hi: [f32; 4],
    /// The reach bounds `plane` tests against, with [`REACH_SLACK`]: beyond the stretched arm, and
    /// within the folded one (hand outside, hand inside).
    reach_hi: f32,
    reach_lo: f32,
    reach_lo_hand: f32,
    /// Built on first need, as the limit geometry (six `sin_cos`, which `Arm::solve` would
    /// otherwise pay on every call): shoulder, elbow and wrist pitch, the centre of each range as
    /// a direction (cos, sin) and the cosine of its half-width plus [`CLEAR_MARGIN`], below which
    /// a joint's direction lies clearly outside the range (−2, never, for a range within 0.05 rad
    /// of a full turn).
    clear: OnceCell<[(f32, f32, f32); 3]>,
}

/// Branch-independent geometry of one target.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Plane {
    /// Front-branch base yaw (rad).
    pub yaw: f32,
    /// Planar target: outward reach and height above the shoulder (cm).
    pub r: f32,
    pub h: f32,
    /// Distance from the shoulder (cm).
    pub dist: f32,
    /// cos δ_hi and cos δ_lo (clamped to [-1, 1]).
    pub cos_hi: f32,
    pub cos_lo: f32,
}

/// Front-frame planar joints for both elbows at one pitch.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PlanarPair {
    pub up: [f32; 3],
    pub down: [f32; 3],
}

impl Solver {
    /// Precomputes an arm's constants.
    #[must_use]
    pub fn new(arm: &Arm) -> Self {
        let (l1, l2, l3) = (arm.l1, arm.l2, arm.l3);
        let e = arm.limit(Joint::Elbow);
        // |θ3| range the elbow allows (either sign, since the branches mirror it).
        let mag_hi = e.min.abs().max(e.max.abs()).min(PI);
        let mag_lo = if e.min <= 0.0 && e.max >= 0.0 {
            0.0
        } else {
            e.min.abs().min(e.max.abs())
        };
        let law = |m: f32| sqrt((l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * sin_cos(m).1).max(0.0));
        let w_max = if mag_lo == 0.0 { l1 + l2 } else { law(mag_lo) };
        let w_min = law(mag_hi);
        let slack = REACH_SLACK * (w_max + l3);
        Self {
            arm: *arm,
            l1,
            l2,
            l3,
            w_max,
            w_min,
            reach_hi: w_max + l3 + slack,
            reach_lo: w_min - slack,
            reach_lo_hand: l3 - w_max - slack,
            lo: core::array::from_fn(|i| arm.limits[i].min - LIMIT_SLACK),
            hi: core::array::from_fn(|i| arm.limits[i].max + LIMIT_SLACK),
            l1l2_sq: l1 * l1 + l2 * l2,
            inv_2l1l2: 1.0 / (2.0 * l1 * l2),
            limit_geometry: OnceCell::new(),
            slack_geometry: OnceCell::new(),
            centres: core::array::from_fn(|i| 0.5 * (arm.limits[i].min + arm.limits[i].max)),
            clear: OnceCell::new(),
        }
    }

    /// The geometry of the limits themselves, for the first pass of the in-limit pitch search.
    pub(crate) fn limit_geometry(&self) -> &LimitGeometry {
        self.limit_geometry
            .get_or_init(|| LimitGeometry::new(&self.arm))
    }

    /// The branches whose base angle is within its range: it does not depend on the pitch, so
    /// the pitch searches rule branches out once.
    #[inline]
    pub(crate) fn open_branches(&self, p: &Plane) -> [bool; 4] {
        Branch::ALL.map(|b| self.arm.limits[0].contains(self.base_angle(p, b)))
    }

    /// The clear test's ranges (see the field).
    #[inline]
    pub(crate) fn clear_ranges(&self) -> &[(f32, f32, f32); 3] {
        self.clear.get_or_init(|| {
            core::array::from_fn(|i| {
                let l = self.arm.limits[i + 1];
                let (s, c) = sin_cos(0.5 * (l.min + l.max));
                let half = 0.5 * (l.max - l.min) + CLEAR_MARGIN;
                (
                    c,
                    s,
                    if half < PI - 0.05 {
                        sin_cos(half).1
                    } else {
                        -2.0
                    },
                )
            })
        })
    }

    /// The limits widened by [`SLACK_WIDENING`], for the second pass of the in-limit pitch search.
    pub(crate) fn slack_geometry(&self) -> &LimitGeometry {
        self.slack_geometry
            .get_or_init(|| LimitGeometry::widened(&self.arm, SLACK_WIDENING))
    }

    /// The constants `nearest_candidate` uses, for the batch's search over lanes.
    pub(crate) fn search_constants(&self) -> SearchConstants {
        let (lo_sq, hi_sq) = self.wrist_bounds_sq();
        SearchConstants {
            nudges: NUDGES,
            nudge_excess: NUDGE_EXCESS,
            nudge_shift: self.l3 * NUDGE_TURN,
            lo_sq,
            hi_sq,
            home: self.arm.home.joints.to_array(),
            limits: core::array::from_fn(|i| (self.arm.limits[i].min, self.arm.limits[i].max)),
        }
    }

    /// The bounds (squared, with relative slack) on the wrist distance a boundary pitch must keep.
    fn wrist_bounds_sq(&self) -> (f32, f32) {
        let w_bounds = [self.w_max * self.w_max, self.w_min * self.w_min];
        (w_bounds[1] * (1.0 - 1e-5), w_bounds[0] * (1.0 + 1e-5))
    }

    /// Whether a pose found on the limits' boundaries is on them to rounding (else the widened
    /// limits are searched too).
    pub(crate) fn on_limits(&self, j: &Joints) -> bool {
        self.excess(j) <= BOUNDARY_ROUNDING
    }

    /// The arm this solver was built for.
    #[must_use]
    pub fn arm(&self) -> &Arm {
        &self.arm
    }

    /// Largest distance from the shoulder the tip reaches (cm).
    #[must_use]
    pub fn max_reach(&self) -> f32 {
        self.w_max + self.l3
    }

    /// Smallest distance from the shoulder the tip reaches (cm).
    #[must_use]
    pub fn min_reach(&self) -> f32 {
        (self.w_min - self.l3).max(self.l3 - self.w_max).max(0.0)
    }

    /// Branch-independent geometry, or why the target cannot be reached at any pitch.
    #[inline(always)]
    pub(crate) fn plane(&self, x: f32, y: f32, z: f32, prev_yaw: f32) -> Result<Plane, IkError> {
        if !(x.is_finite() && y.is_finite() && z.is_finite()) {
            return Err(IkError::NotFinite);
        }
        let rho = norm2(x, y);
        let (yaw, r) = if rho >= AXIS_EPS_CM {
            (atan2(y, x), rho)
        } else {
            let (s, c) = sin_cos(prev_yaw);
            (prev_yaw, x * c + y * s)
        };
        let h = z - self.arm.base_height;
        let dist = norm2(r, h);
        let l3 = self.l3;
        if dist > self.reach_hi {
            return Err(IkError::OutOfReach {
                distance_cm: dist,
                max_reach_cm: self.max_reach(),
            });
        }
        if dist + l3 < self.reach_lo || dist < self.reach_lo_hand {
            return Err(IkError::TooClose {
                distance_cm: dist,
                min_reach_cm: self.min_reach(),
            });
        }
        let (cos_hi, cos_lo) = if dist > 1e-6 {
            let k = 1.0 / (2.0 * l3 * dist);
            let base = dist * dist + l3 * l3;
            (
                ((base - self.w_max * self.w_max) * k).clamp(-1.0, 1.0),
                ((base - self.w_min * self.w_min) * k).clamp(-1.0, 1.0),
            )
        } else {
            // At the shoulder every pitch gives |w| = L3, checked above.
            (-1.0, 1.0)
        };
        Ok(Plane {
            yaw,
            r,
            h,
            dist,
            cos_hi,
            cos_lo,
        })
    }

    /// The pitch to try first: the fixed one (or why it cannot reach), or the reaching pitch nearest
    /// the preference; with its sine and cosine. Normalised to [−π, π] through its sine and cosine.
    #[inline(always)]
    fn first_pitch(&self, p: &Plane, policy: PitchPolicy) -> Result<(f32, f32, f32), IkError> {
        let raw = policy.angle();
        let (s, c) = sin_cos(raw);
        let pitch = if raw.abs() <= PI { raw } else { atan2(s, c) };
        match policy {
            PitchPolicy::Fixed(_) => {
                self.check_fixed_pitch(p, pitch, s, c)?;
                Ok((pitch, s, c))
            }
            PitchPolicy::Auto { .. } => Ok(self.nearest_reaching_pitch(p, pitch, s, c)),
        }
    }

    /// The base angle of a branch, wrapped into the base's range.
    #[inline(always)]
    pub(crate) fn base_angle(&self, p: &Plane, branch: Branch) -> f32 {
        let raw = match branch.reach {
            Reach::Front => p.yaw,
            Reach::Over => p.yaw + PI,
        };
        self.centres[0] + wrap_angle(raw - self.centres[0])
    }

    /// Both elbows' front-frame (θ2, θ3, θ4) for pitch `phi` with `(sin φ, cos φ)` given.
    #[inline(always)]
    pub(crate) fn planar(&self, p: &Plane, phi: f32, sin_phi: f32, cos_phi: f32) -> PlanarPair {
        let wr = p.r - self.l3 * cos_phi;
        let wh = p.h - self.l3 * sin_phi;
        let c3 = ((wr * wr + wh * wh - self.l1l2_sq) * self.inv_2l1l2).clamp(-1.0, 1.0);
        let s3 = sqrt((1.0 - c3) * (1.0 + c3));
        let mag = atan2(s3, c3);
        let line = atan2(wh, wr);
        let k = atan2(self.l2 * s3, self.l1 + self.l2 * c3);
        // Unwrapped here: `branch_joints` wraps each angle once, into its joint's range.
        let up2 = line + k;
        let down2 = line - k;
        PlanarPair {
            up: [up2, -mag, phi - up2 + mag],
            down: [down2, mag, phi - down2 - mag],
        }
    }

    /// The joints of one branch from the planar pair.
    #[inline(always)]
    pub(crate) fn branch_joints(&self, p: &Plane, pair: &PlanarPair, branch: Branch) -> Joints {
        let q = match branch.elbow {
            Elbow::Up => pair.up,
            Elbow::Down => pair.down,
        };
        let raw = match branch.reach {
            Reach::Front => [p.yaw, q[0], q[1], q[2]],
            // The same physical pose seen from the other side: mirror the vertical plane.
            Reach::Over => [p.yaw + PI, PI - q[0], -q[1], -q[2]],
        };
        // Each angle in the turn centred on its joint's range, so a range such as the shoulder's
        // 0°–180° is never cut by the ±180° seam.
        let c = self.centres;
        Joints::new(
            c[0] + wrap_angle(raw[0] - c[0]),
            c[1] + wrap_angle(raw[1] - c[1]),
            c[2] + wrap_angle(raw[2] - c[2]),
            c[3] + wrap_angle(raw[3] - c[3]),
        )
    }

    #[inline(always)]
    pub(crate) fn in_limits(&self, j: &Joints) -> bool {
        let (lo, hi) = (&self.lo, &self.hi);
        (j.base >= lo[0])
            & (j.base <= hi[0])
            & (j.shoulder >= lo[1])
            & (j.shoulder <= hi[1])
            & (j.elbow >= lo[2])
            & (j.elbow <= hi[2])
            & (j.wrist_pitch >= lo[3])
            & (j.wrist_pitch <= hi[3])
    }

    /// Total excess over the limits (rad), for ranking poses that break them.
    fn excess(&self, j: &Joints) -> f32 {
        let l = &self.arm.limits;
        l[0].excess(j.base)
            + l[1].excess(j.shoulder)
            + l[2].excess(j.elbow)
            + l[3].excess(j.wrist_pitch)
    }

    /// The reaching pitch nearest `preferred`, with its sine and cosine. Trigonometry-free when
    /// the preferred pitch itself reaches.
    #[inline(always)]
    fn nearest_reaching_pitch(
        &self,
        p: &Plane,
        preferred: f32,
        sin_pref: f32,
        cos_pref: f32,
    ) -> (f32, f32, f32) {
        if p.dist <= 1e-6 {
            return (preferred, sin_pref, cos_pref);
        }
        let inv = 1.0 / p.dist;
        let (cos_psi, sin_psi) = (p.r * inv, p.h * inv);
        // cos(preferred − ψ), compared with cos δ_hi and cos δ_lo (cos falls on [0, π]).
        let cos_u = cos_pref * cos_psi + sin_pref * sin_psi;
        let bound_cos = if cos_u < p.cos_hi {
            p.cos_hi
        } else if cos_u > p.cos_lo {
            p.cos_lo
        } else {
            return (preferred, sin_pref, cos_pref);
        };
        // Which side of ψ the preference lies: sign of sin(preferred − ψ).
        let sin_u = sin_pref * cos_psi - cos_pref * sin_psi;
        let side = if sin_u >= 0.0 { 1.0 } else { -1.0 };
        let sin_d = side * sqrt((1.0 - bound_cos) * (1.0 + bound_cos));
        // φ = ψ ± δ, its sine and cosine by the angle-sum formulas.
        let cos_phi = cos_psi * bound_cos - sin_psi * sin_d;
        let sin_phi = sin_psi * bound_cos + cos_psi * sin_d;
        (atan2(sin_phi, cos_phi), sin_phi, cos_phi)
    }

    /// Solves for the in-limit pose nearest `previous`.
    ///
    /// # Errors
    /// The [`IkError`] saying why no pose reaches the target within the limits.
    pub fn solve_near(&self, target: Target, previous: &Joints) -> Result<Solution, IkError> {
        let pitch = target.pitch.angle();
        if !pitch.is_finite() {
            return Err(IkError::NotFinite);
        }
        let p = self.plane(target.x, target.y, target.z, previous.base)?;
        let (phi, sin_phi, cos_phi) = self.first_pitch(&p, target.pitch)?;
        let pair = self.planar(&p, phi, sin_phi, cos_phi);
        // The base angle alone rules out half the branches when its range is under 180°: front
        // and reaching over are each tested once.
        let open = [Reach::Front, Reach::Over].map(|reach| {
            let b = self.base_angle(
                &p,
                Branch {
                    reach,
                    elbow: Elbow::Up,
                },
            );
            (b >= self.lo[0]) & (b <= self.hi[0])
        });
        let poses = Branch::ALL.map(|b| self.branch_joints(&p, &pair, b));
        let mut best = None;
        let mut best_d = f32::INFINITY;
        for (i, joints) in poses.iter().enumerate() {
            if open[i / 2] && self.in_limits(joints) {
                let d = joints.distance_squared(*previous);
                if best.is_none() || d < best_d {
                    (best, best_d) = (Some(i), d);
                }
            }
        }
        if let Some(i) = best {
            return Ok(Solution {
                joints: poses[i],
                pitch: phi,
                branch: Branch::ALL[i],
            });
        }
        if let PitchPolicy::Auto { preferred } = target.pitch
            && let Some(s) = self.constrained(&p, preferred, previous, None)
        {
            return Ok(s);
        }
        // Nothing fits. The base yaw follows from the target's direction alone, so when every
        // branch needs the base outside its range, no pitch can help: that is the reason.
        let base = self.arm.limit(Joint::Base);
        if poses.iter().all(|j| !base.contains(j.base)) {
            let nearest = poses
                .iter()
                .min_by(|a, b| base.excess(a.base).total_cmp(&base.excess(b.base)))
                .copied()
                .unwrap_or(*previous);
            return Err(IkError::JointLimit {
                joint: Joint::Base,
                angle: nearest.base,
                min: base.min,
                max: base.max,
            });
        }
        // Otherwise report the joint that the least-violating pose breaks the most.
        let least_bad = poses
            .into_iter()
            .min_by(|a, b| self.excess(a).total_cmp(&self.excess(b)))
            .unwrap_or(*previous);
        Err(self.worst_violation(&least_bad))
    }

    /// The joint of `joints` furthest outside its range.
    fn worst_violation(&self, joints: &Joints) -> IkError {
        let a = joints.to_array();
        let mut worst = (0.0f32, Joint::Base);
        for joint in [
            Joint::Base,
            Joint::Shoulder,
            Joint::Elbow,
            Joint::WristPitch,
        ] {
            let e = self.arm.limit(joint).excess(a[joint.index()]);
            if e > worst.0 {
                worst = (e, joint);
            }
        }
        let l = self.arm.limit(worst.1);
        IkError::JointLimit {
            joint: worst.1,
            angle: a[worst.1.index()],
            min: l.min,
            max: l.max,
        }
    }

    /// Whether a fixed pitch (with its sine and cosine) reaches; if not, the nearest that does.
    fn check_fixed_pitch(
        &self,
        p: &Plane,
        pitch: f32,
        sin_p: f32,
        cos_p: f32,
    ) -> Result<(), IkError> {
        if p.dist <= 1e-6 {
            return Ok(());
        }
        // cos(pitch − ψ) against cos δ_hi and cos δ_lo, as in `nearest_reaching_pitch`; the
        // tolerance lets a pitch exactly on the window's edge (the upright pose, a straight
        // elbow) through.
        let inv = 1.0 / p.dist;
        let cos_u = cos_p * p.r * inv + sin_p * p.h * inv;
        // The tolerance below is at least 1e-6: within that, no need to compute it.
        if cos_u >= p.cos_hi - 1e-6 && cos_u <= p.cos_lo + 1e-6 {
            return Ok(());
        }
        // (dist² + L3² − |w|²)/(2·L3·dist) rounds by a few ulps of its terms, amplified by
        // dist/L3: a short hand at full reach puts a pose's own pitch past a flat 1e-6.
        let w_max_sq = self.w_max * self.w_max;
        let tol = 1e-6
            + 4.0 * f32::EPSILON * (p.dist * p.dist + self.l3 * self.l3 + w_max_sq)
                / (2.0 * self.l3 * p.dist);
        if cos_u >= p.cos_hi - tol && cos_u <= p.cos_lo + tol {
            return Ok(());
        }
        // Outside the window by more than the tolerance: the nearest end of it, by the same
        // trigonometry-light construction auto pitch uses (one square root, one atan2).
        let (nearest, _, _) = self.nearest_reaching_pitch(p, pitch, sin_p, cos_p);
        Err(IkError::PitchInfeasible { pitch, nearest })
    }

    /// The in-limit solution whose pitch is nearest `preferred`, exactly (see [`super::pitch`]);
    /// among branches at that pitch, the one nearest `previous`. `only` restricts it to one branch.
    pub(crate) fn constrained(
        &self,
        p: &Plane,
        preferred: f32,
        previous: &Joints,
        only: Option<Branch>,
    ) -> Option<Solution> {
        self.constrained_with::<true>(p, preferred, previous, only)
    }

    /// [`Self::constrained`]; with `SKIP_CLEAR` false every candidate is tried in full, for the
    /// test that passing clearly outside pitches by changes no answer.
    fn constrained_with<const SKIP_CLEAR: bool>(
        &self,
        p: &Plane,
        preferred: f32,
        previous: &Joints,
        only: Option<Branch>,
    ) -> Option<Solution> {
        let mut open = self.open_branches(p);
        if let Some(only) = only {
            for b in Branch::ALL {
                open[b.index()] &= b == only;
            }
        }
        if !open.iter().any(|&o| o) {
            return None;
        }
        let exact = self.limit_geometry();
        let on_limits = self.nearest_candidate::<SKIP_CLEAR>(p, exact, preferred, previous, open);
        if let Some(s) = on_limits
            && self.on_limits(&s.joints)
        {
            return Some(s);
        }
        // In limits only within the slack (or not at all): the boundaries of the widened limits
        // bound what the limit check accepts; the nearer of the two passes wins.
        let widened = self.slack_geometry();
        let in_slack = self.nearest_candidate::<SKIP_CLEAR>(p, widened, preferred, previous, open);
        match (on_limits, in_slack) {
            (Some(a), Some(b)) => {
                let gap = |s: &Solution| -sin_cos(s.pitch - preferred).1;
                Some(if gap(&b) < gap(&a) { b } else { a })
            }
            (a, b) => a.or(b),
        }
    }

    /// The in-limit solution at the boundary pitch of `geometry` nearest `preferred`, among the
    /// `open` branches.
    fn nearest_candidate<const SKIP_CLEAR: bool>(
        &self,
        p: &Plane,
        geometry: &LimitGeometry,
        preferred: f32,
        previous: &Joints,
        open: [bool; 4],
    ) -> Option<Solution> {
        let cands = Candidates::build(geometry, self.l3, p.r, p.h, p.dist);
        let (s, c) = sin_cos(preferred);
        let pref = Dir { c, s };
        // Nearer the preference means a larger cos(φ − preferred): rank by minus the dot product.
        let mut gap = [f32::INFINITY; MAX_CANDIDATES];
        for (g, d) in gap.iter_mut().zip(&cands.dirs[..cands.len]) {
            *g = -(d.c * pref.c + d.s * pref.s);
        }
        let (lo_sq, hi_sq) = self.wrist_bounds_sq();
        let ranges = self.clear_ranges();
        // No nudge turns the hand by more than NUDGE_TURN, so none moves the wrist by more than
        // `shift`, nor its squared distance by more than `2 |w| shift + shift²` (|w| ≤ P + L3);
        // twice that clears rounding. A candidate whose wrist is further out of range than that
        // has every nudge out of range too, and is passed by.
        let shift = self.l3 * NUDGE_TURN;
        let beyond = 2.0 * (2.0 * (p.dist + self.l3) * shift + shift * shift);
        for _ in 0..cands.len {
            // Nearest untried candidate (the first of equals). Sorting them once instead was
            // measured (callgrind, `ik_count`): 4 % fewer instructions on the grid, where many
            // targets try every candidate, 2.4 % more on random reachable ones, where the first or
            // second holds.
            let mut i = 0;
            for j in 1..cands.len {
                if gap[j] < gap[i] {
                    i = j;
                }
            }
            if !gap[i].is_finite() {
                break;
            }
            gap[i] = f32::INFINITY;
            // A limit boundary is computed to f32 precision; where the elbow is nearly straight the
            // law of cosines amplifies that to ~1e-4 rad, which can put the boundary pose just past
            // the limit. Then try pitches a hair to either side (bounded: four more at most).
            let exact = cands.dirs[i];
            for (k, (nc, ns)) in NUDGES.iter().enumerate() {
                let d = if k == 0 {
                    exact
                } else {
                    Dir {
                        c: exact.c * nc - exact.s * ns,
                        s: exact.s * nc + exact.c * ns,
                    }
                };
                let wr = p.r - self.l3 * d.c;
                let wh = p.h - self.l3 * d.s;
                let w_sq = wr * wr + wh * wh;
                if !(lo_sq..=hi_sq).contains(&w_sq) {
                    if SKIP_CLEAR && k == 0 && !(lo_sq - beyond..=hi_sq + beyond).contains(&w_sq) {
                        break;
                    }
                    continue;
                }
                // Most candidates of a target with no in-limit pose leave every branch far
                // outside some range: that costs a third of the full try below to see, and the
                // full try would find nothing and (its least excess over NUDGE_EXCESS) not nudge.
                if SKIP_CLEAR && self.clearly_outside(ranges, d, wr, wh, w_sq, open) {
                    if k == 0 {
                        break;
                    }
                    continue;
                }
                let phi = d.angle();
                let pair = self.planar(p, phi, d.s, d.c);
                let mut best: Option<(f32, Solution)> = None;
                let mut least_excess = f32::INFINITY;
                for branch in Branch::ALL {
                    if !open[branch.index()] {
                        continue;
                    }
                    let joints = self.branch_joints(p, &pair, branch);
                    if self.in_limits(&joints) {
                        let dj = joints.distance_squared(*previous);
                        if best.is_none_or(|(bd, _)| dj < bd) {
                            best = Some((
                                dj,
                                Solution {
                                    joints,
                                    pitch: phi,
                                    branch,
                                },
                            ));
                        }
                    } else {
                        least_excess = least_excess.min(self.excess(&joints));
                    }
                }
                if let Some((_, s)) = best {
                    return Some(s);
                }
                if k == 0 && least_excess > NUDGE_EXCESS {
                    break;
                }
            }
        }
        None
    }

    /// Whether at pitch `d` (wrist at (`wr`, `wh`), `w_sq` from the shoulder) every `open` branch
    /// has a planar joint more than [`CLEAR_MARGIN`] outside its range: the joints as directions,
    /// from the same triangle `planar` solves with three `atan2`, here with one square root and
    /// products of unit vectors, each tested by one dot product with its range's centre. NaN (a
    /// degenerate triangle) never counts as outside.
    #[inline(always)]
    pub(crate) fn clearly_outside(
        &self,
        ranges: &[(f32, f32, f32); 3],
        d: Dir,
        wr: f32,
        wh: f32,
        w_sq: f32,
        open: [bool; 4],
    ) -> bool {
        let c3 = ((w_sq - self.l1l2_sq) * self.inv_2l1l2).clamp(-1.0, 1.0);
        let s3 = sqrt((1.0 - c3) * (1.0 + c3));
        // The shoulder's angle of the triangle (`planar`'s k) as (a, b); |(a, b)| = |w|.
        let a = self.l1 + self.l2 * c3;
        let b = self.l2 * s3;
        let inv = 1.0 / sqrt(w_sq * (a * a + b * b));
        // θ2 = line ± k, the wrist's direction turned by the triangle's angle.
        let up2 = ((wr * a - wh * b) * inv, (wh * a + wr * b) * inv);
        let down2 = ((wr * a + wh * b) * inv, (wh * a - wr * b) * inv);
        let times = |(x, y): (f32, f32), (u, v): (f32, f32)| (x * u - y * v, x * v + y * u);
        let conj = |(x, y): (f32, f32)| (x, -y);
        let outside = |i: usize, (x, y): (f32, f32)| {
            let (cc, cs, below) = ranges[i];
            x * cc + y * cs < below
        };
        for branch in Branch::ALL {
            if !open[branch.index()] {
                continue;
            }
            let (t2, t3) = match branch.elbow {
                Elbow::Up => (up2, (c3, -s3)),
                Elbow::Down => (down2, (c3, s3)),
            };
            // θ4 = φ − θ2 − θ3.
            let t4 = times((d.c, d.s), conj(times(t2, t3)));
            let (t2, t3, t4) = match branch.reach {
                Reach::Front => (t2, t3, t4),
                // π − θ2, −θ3, −θ4.
                Reach::Over => ((-t2.0, t2.1), conj(t3), conj(t4)),
            };
            if !(outside(0, t2) || outside(1, t3) || outside(2, t4)) {
                return false;
            }
        }
        true
    }

    /// Every branch's solution. With auto pitch each branch gets its own in-limit pitch nearest the
    /// preference when one exists; otherwise the branch is listed at the reaching pitch, flagged.
    ///
    /// # Errors
    /// [`IkError`] when no pitch reaches the target at all (not finite, out of reach, too close,
    /// fixed pitch infeasible). Joint limits never make this fail: they are flagged per branch.
    pub fn solutions_near(&self, target: Target, previous: &Joints) -> Result<Solutions, IkError> {
        let pitch = target.pitch.angle();
        if !pitch.is_finite() {
            return Err(IkError::NotFinite);
        }
        let p = self.plane(target.x, target.y, target.z, previous.base)?;
        let (phi, sin_phi, cos_phi) = self.first_pitch(&p, target.pitch)?;
        let pair = self.planar(&p, phi, sin_phi, cos_phi);
        let candidates = Branch::ALL.map(|branch| {
            let joints = self.branch_joints(&p, &pair, branch);
            let direct = Solution {
                joints,
                pitch: phi,
                branch,
            };
            if self.in_limits(&joints) {
                return Candidate {
                    solution: direct,
                    limit_error: None,
                };
            }
            if let PitchPolicy::Auto { preferred } = target.pitch
                && let Some(s) = self.constrained(&p, preferred, previous, Some(branch))
            {
                return Candidate {
                    solution: s,
                    limit_error: None,
                };
            }
            Candidate {
                solution: direct,
                limit_error: Some(self.worst_violation(&joints)),
            }
        });
        Ok(Solutions { candidates })
    }
}

impl Arm {
    /// Solves for the in-limit pose nearest the home pose.
    ///
    /// # Errors
    /// The [`IkError`] saying why no pose reaches the target within the limits.
    pub fn solve(&self, target: Target) -> Result<Solution, IkError> {
        Solver::new(self).solve_near(target, &self.home.joints)
    }

    /// Solves for the in-limit pose nearest `previous`, so streamed motion never flips branch
    /// needlessly.
    ///
    /// # Errors
    /// The [`IkError`] saying why no pose reaches the target within the limits.
    pub fn solve_near(&self, target: Target, previous: &Joints) -> Result<Solution, IkError> {
        Solver::new(self).solve_near(target, previous)
    }

    /// Every branch's solution (front/over × elbow up/down), each flagged in or out of limits.
    ///
    /// # Errors
    /// [`IkError`] when no pitch reaches the target at all.
    pub fn solutions(&self, target: Target) -> Result<Solutions, IkError> {
        Solver::new(self).solutions_near(target, &self.home.joints)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::JointLimit;

    /// A small deterministic generator of `f32` in [0, 1).
    struct Noise(u32);

    impl Noise {
        fn next(&mut self) -> f32 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 17;
            self.0 ^= self.0 << 5;
            (self.0 >> 8) as f32 / (1u32 << 24) as f32
        }

        fn within(&mut self, lo: f32, hi: f32) -> f32 {
            lo + (hi - lo) * self.next()
        }

        /// A point anywhere in the cube of `solver`'s reach about its shoulder.
        fn point(&mut self, solver: &Solver) -> [f32; 3] {
            let reach = solver.max_reach();
            let (x, y) = (self.within(-reach, reach), self.within(-reach, reach));
            [x, y, solver.arm.base_height + self.within(-reach, reach)]
        }
    }

    /// The paper's arm, then arms with random links and random sub-ranges of the first four
    /// joints, some of them nearly a full turn (where the clear test must never pass a pitch by).
    fn arms(n: usize) -> impl Iterator<Item = Arm> {
        let mut noise = Noise(0x2545_f491);
        (0..n).map(move |i| {
            let mut arm = Arm::paper();
            if i == 0 {
                return arm;
            }
            arm.base_height = noise.within(0.0, 20.0);
            arm.l1 = noise.within(3.0, 30.0);
            arm.l2 = noise.within(3.0, 30.0);
            arm.l3 = noise.within(3.0, 30.0);
            for limit in &mut arm.limits[..4] {
                let width = if noise.next() < 0.15 {
                    noise.within(350.0, 360.0)
                } else {
                    noise.within(5.0, 300.0)
                };
                let min = noise.within(-180.0, 180.0 - width.min(359.0));
                *limit = JointLimit::from_degrees(min, min + width);
            }
            arm
        })
    }

    fn same(a: Option<Solution>, b: Option<Solution>) -> bool {
        match (a, b) {
            (None, None) => true,
            (Some(a), Some(b)) => {
                a.branch == b.branch
                    && a.pitch.to_bits() == b.pitch.to_bits()
                    && a.joints
                        .to_array()
                        .iter()
                        .zip(b.joints.to_array())
                        .all(|(x, y)| x.to_bits() == y.to_bits())
            }
            _ => false,
        }
    }

    /// Where `clearly_outside` says a pitch is, every open branch's pose (as the full try builds
    /// it) is outside the limits and past them by more than the nudges' threshold: passing it by
    /// is what the full try would do. Pitches at random, and every boundary pitch of both passes'
    /// geometries, where one joint is exactly on its limit.
    #[test]
    fn a_clearly_outside_pitch_is_outside_every_open_branch() {
        let mut noise = Noise(0x0bad_cafe);
        let (mut passed_by, mut tried) = (0, 0);
        for arm in arms(60) {
            let solver = Solver::new(&arm);
            for _ in 0..400 {
                let [x, y, z] = noise.point(&solver);
                let Ok(p) = solver.plane(x, y, z, 0.0) else {
                    continue;
                };
                let open = solver.open_branches(&p);
                let mut dirs = [Dir { c: 1.0, s: 0.0 }; 2 * MAX_CANDIDATES + 8];
                let mut len = 0;
                for g in [solver.limit_geometry(), solver.slack_geometry()] {
                    let c = Candidates::build(g, solver.l3, p.r, p.h, p.dist);
                    dirs[len..len + c.len].copy_from_slice(&c.dirs[..c.len]);
                    len += c.len;
                }
                for _ in 0..8 {
                    let (s, c) = sin_cos(noise.within(-PI, PI));
                    dirs[len] = Dir { c, s };
                    len += 1;
                }
                for d in &dirs[..len] {
                    let wr = p.r - solver.l3 * d.c;
                    let wh = p.h - solver.l3 * d.s;
                    let w_sq = wr * wr + wh * wh;
                    if !solver.clearly_outside(solver.clear_ranges(), *d, wr, wh, w_sq, open) {
                        tried += 1;
                        continue;
                    }
                    passed_by += 1;
                    let pair = solver.planar(&p, d.angle(), d.s, d.c);
                    for branch in Branch::ALL.into_iter().filter(|b| open[b.index()]) {
                        let j = solver.branch_joints(&p, &pair, branch);
                        assert!(
                            !solver.in_limits(&j) && solver.excess(&j) > NUDGE_EXCESS,
                            "{arm:?}: target ({x}, {y}, {z}), pitch {d:?}, {branch:?}: {j:?}"
                        );
                    }
                }
            }
        }
        // Both outcomes are common, so the test sees the filter at work.
        assert!(
            passed_by > 10_000 && tried > 10_000,
            "{passed_by} passed by, {tried} tried"
        );
    }

    /// The search with the clear test and the far-out-of-range shortcut gives the same answer, to
    /// the bit, as trying every candidate in full, for every branch restriction, on arms with
    /// random links and limits.
    #[test]
    fn passing_clear_pitches_by_changes_no_answer() {
        let mut noise = Noise(0x1234_5678);
        let (mut found, mut none) = (0, 0);
        for arm in arms(40) {
            let solver = Solver::new(&arm);
            for _ in 0..300 {
                let [x, y, z] = noise.point(&solver);
                let Ok(p) = solver.plane(x, y, z, 0.0) else {
                    continue;
                };
                let preferred = noise.within(-PI, PI);
                let previous = arm.home.joints;
                for only in [None].into_iter().chain(Branch::ALL.map(Some)) {
                    let fast = solver.constrained_with::<true>(&p, preferred, &previous, only);
                    let full = solver.constrained_with::<false>(&p, preferred, &previous, only);
                    assert!(
                        same(fast, full),
                        "{arm:?}: target ({x}, {y}, {z}), preferring {preferred}, {only:?}: \
                         {fast:?} against {full:?}"
                    );
                    if fast.is_some() {
                        found += 1
                    } else {
                        none += 1
                    }
                }
            }
        }
        assert!(found > 5_000 && none > 5_000, "{found} found, {none} none");
    }
}
