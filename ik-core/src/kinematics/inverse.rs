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
//! pitch; when that pose breaks a joint limit, a bounded search (fixed sample count, fixed bisection
//! steps) finds the in-limit pitch nearest the preferred one.

use crate::arm::{Arm, LIMIT_SLACK};
use crate::error::IkError;
use crate::joints::{Joint, Joints};
use crate::kinematics::target::{
    Branch, Candidate, Elbow, PitchPolicy, Reach, Solution, Solutions, Target,
};
use crate::math::{PI, acos, atan2, hypot, sin_cos, sqrt, wrap_angle};

/// Below this horizontal distance (cm) from the base axis the base yaw is undefined and the
/// previous yaw is kept.
const AXIS_EPS_CM: f32 = 1e-4;
/// Relative slack on the reach bounds, so targets exactly on the envelope (the upright pose) solve.
const REACH_SLACK: f32 = 1e-6;
/// Samples per pitch interval in the bounded joint-limit search.
const SEARCH_SAMPLES: usize = 64;
/// Bisection steps refining the sample nearest the preferred pitch.
const SEARCH_BISECTIONS: usize = 24;
/// Pitches closer than this (rad) count as equally near the preference; the nearer pose then wins.
const PITCH_TIE: f32 = 1e-3;

/// Constants of one arm, precomputed for many solves. `Arm::solve` builds one per call; hot loops
/// (batches, the workspace map) build it once.
#[derive(Clone, Copy, Debug)]
pub struct Solver {
    arm: Arm,
    l1: f32,
    l2: f32,
    l3: f32,
    /// Longest wrist distance from the shoulder the elbow range allows (cm).
    w_max: f32,
    /// Shortest wrist distance from the shoulder the elbow range allows (cm).
    w_min: f32,
    l1l2_sq: f32,
    inv_2l1l2: f32,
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
struct PlanarPair {
    up: [f32; 3],
    down: [f32; 3],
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
        Self {
            arm: *arm,
            l1,
            l2,
            l3,
            w_max: if mag_lo == 0.0 { l1 + l2 } else { law(mag_lo) },
            w_min: law(mag_hi),
            l1l2_sq: l1 * l1 + l2 * l2,
            inv_2l1l2: 1.0 / (2.0 * l1 * l2),
        }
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
        let rho = hypot(x, y);
        let (yaw, r) = if rho >= AXIS_EPS_CM {
            (atan2(y, x), rho)
        } else {
            let (s, c) = sin_cos(prev_yaw);
            (prev_yaw, x * c + y * s)
        };
        let h = z - self.arm.base_height;
        let dist = hypot(r, h);
        let l3 = self.l3;
        let slack = REACH_SLACK * (self.w_max + l3);
        if dist > self.w_max + l3 + slack {
            return Err(IkError::OutOfReach {
                distance_cm: dist,
                max_reach_cm: self.max_reach(),
            });
        }
        if dist + l3 < self.w_min - slack || dist < l3 - self.w_max - slack {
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

    /// Both elbows' front-frame (θ2, θ3, θ4) for pitch `phi` with `(sin φ, cos φ)` given.
    #[inline(always)]
    fn planar(&self, p: &Plane, phi: f32, sin_phi: f32, cos_phi: f32) -> PlanarPair {
        let wr = p.r - self.l3 * cos_phi;
        let wh = p.h - self.l3 * sin_phi;
        let c3 = ((wr * wr + wh * wh - self.l1l2_sq) * self.inv_2l1l2).clamp(-1.0, 1.0);
        let s3 = sqrt((1.0 - c3) * (1.0 + c3));
        let mag = atan2(s3, c3);
        let line = atan2(wh, wr);
        let k = atan2(self.l2 * s3, self.l1 + self.l2 * c3);
        let up2 = wrap_angle(line + k);
        let down2 = wrap_angle(line - k);
        PlanarPair {
            up: [up2, -mag, wrap_angle(phi - up2 + mag)],
            down: [down2, mag, wrap_angle(phi - down2 - mag)],
        }
    }

    /// The joints of one branch from the planar pair.
    #[inline(always)]
    fn branch_joints(p: &Plane, pair: &PlanarPair, branch: Branch) -> Joints {
        let q = match branch.elbow {
            Elbow::Up => pair.up,
            Elbow::Down => pair.down,
        };
        match branch.reach {
            Reach::Front => Joints::new(p.yaw, q[0], q[1], q[2]),
            // The same physical pose seen from the other side: mirror the vertical plane.
            Reach::Over => Joints::new(wrap_angle(p.yaw + PI), wrap_angle(PI - q[0]), -q[1], -q[2]),
        }
    }

    #[inline(always)]
    fn in_limits(&self, j: &Joints) -> bool {
        let l = &self.arm.limits;
        l[0].contains(j.base)
            && l[1].contains(j.shoulder)
            && l[2].contains(j.elbow)
            && l[3].contains(j.wrist_pitch)
    }

    /// Total excess over the limits (rad), for ranking poses that break them.
    fn excess(&self, j: &Joints) -> f32 {
        let l = &self.arm.limits;
        l[0].excess(j.base)
            + l[1].excess(j.shoulder)
            + l[2].excess(j.elbow)
            + l[3].excess(j.wrist_pitch)
    }

    /// The direction ψ of the target from the shoulder, and δ_lo, δ_hi.
    fn pitch_window(p: &Plane) -> (f32, f32, f32) {
        (atan2(p.h, p.r), acos(p.cos_lo), acos(p.cos_hi))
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
        let (sin_pref, cos_pref) = sin_cos(pitch);
        let (phi, sin_phi, cos_phi) = match target.pitch {
            PitchPolicy::Fixed(f) => {
                self.check_fixed_pitch(&p, f)?;
                (f, sin_pref, cos_pref)
            }
            PitchPolicy::Auto { preferred } => {
                self.nearest_reaching_pitch(&p, preferred, sin_pref, cos_pref)
            }
        };
        let pair = self.planar(&p, phi, sin_phi, cos_phi);
        let mut best: Option<(f32, Solution)> = None;
        let mut least_bad: Option<(f32, Joints)> = None;
        for branch in Branch::ALL {
            let joints = Self::branch_joints(&p, &pair, branch);
            if self.in_limits(&joints) {
                let d = joints.distance_squared(*previous);
                if best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((
                        d,
                        Solution {
                            joints,
                            pitch: phi,
                            branch,
                        },
                    ));
                }
            } else {
                let e = self.excess(&joints);
                if least_bad.is_none_or(|(be, _)| e < be) {
                    least_bad = Some((e, joints));
                }
            }
        }
        if let Some((_, s)) = best {
            return Ok(s);
        }
        if let PitchPolicy::Auto { preferred } = target.pitch {
            let mut found: Option<(f32, f32, Solution)> = None;
            for branch in Branch::ALL {
                if let Some(s) = self.search_branch(&p, preferred, branch) {
                    let dp = wrap_angle(s.pitch - preferred).abs();
                    let dj = s.joints.distance_squared(*previous);
                    let better = match found {
                        None => true,
                        Some((fp, fj, _)) => {
                            dp < fp - PITCH_TIE || (dp <= fp + PITCH_TIE && dj < fj)
                        }
                    };
                    if better {
                        found = Some((dp, dj, s));
                    }
                }
            }
            if let Some((_, _, s)) = found {
                return Ok(s);
            }
        }
        // Nothing fits: report the joint that the least-violating pose breaks the most.
        let joints = least_bad.map(|(_, j)| j).unwrap_or(*previous);
        Err(self.worst_violation(&joints))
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

    fn check_fixed_pitch(&self, p: &Plane, pitch: f32) -> Result<(), IkError> {
        if p.dist <= 1e-6 {
            return Ok(());
        }
        let (psi, d_lo, d_hi) = Self::pitch_window(p);
        let u = wrap_angle(pitch - psi).abs();
        if u > d_hi + LIMIT_SLACK || u < d_lo - LIMIT_SLACK {
            return Err(IkError::PitchInfeasible {
                pitch,
                min: wrap_angle(psi - d_hi),
                max: wrap_angle(psi + d_hi),
            });
        }
        Ok(())
    }

    /// Bounded search for the in-limit pitch of one branch nearest `preferred`.
    fn search_branch(&self, p: &Plane, preferred: f32, branch: Branch) -> Option<Solution> {
        let (psi, d_lo, d_hi) = if p.dist > 1e-6 {
            Self::pitch_window(p)
        } else {
            (0.0, 0.0, PI)
        };
        let eval = |u: f32| -> Option<Joints> {
            let phi = psi + u;
            let (s, c) = sin_cos(phi);
            let pair = self.planar(p, phi, s, c);
            let j = Self::branch_joints(p, &pair, branch);
            self.in_limits(&j).then_some(j)
        };
        let dist_to_pref = |u: f32| wrap_angle(psi + u - preferred).abs();
        let mut best: Option<(f32, f32, f32)> = None; // (distance, u_ok, u_neighbour)
        let n = SEARCH_SAMPLES;
        for side in [1.0f32, -1.0] {
            let step = (d_hi - d_lo) / (n - 1) as f32;
            let mut prev_u: Option<(f32, bool)> = None;
            for i in 0..n {
                let u = side * (d_lo + step * i as f32);
                let ok = eval(u).is_some();
                if ok {
                    let d = dist_to_pref(u);
                    // The neighbour towards the preference: whichever adjacent sample is nearer it.
                    let next = side * (d_lo + step * (i + 1).min(n - 1) as f32);
                    let before = prev_u.map_or(u, |(pu, _)| pu);
                    let neighbour = if dist_to_pref(next) < dist_to_pref(before) {
                        next
                    } else {
                        before
                    };
                    if best.is_none_or(|(bd, _, _)| d < bd) {
                        best = Some((d, u, neighbour));
                    }
                }
                prev_u = Some((u, ok));
            }
        }
        let (_, mut good, mut bad) = best?;
        if eval(bad).is_none() {
            for _ in 0..SEARCH_BISECTIONS {
                let mid = 0.5 * (good + bad);
                if eval(mid).is_some() {
                    good = mid;
                } else {
                    bad = mid;
                }
            }
        }
        let joints = eval(good)?;
        Some(Solution {
            joints,
            pitch: wrap_angle(psi + good),
            branch,
        })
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
        let (sin_pref, cos_pref) = sin_cos(pitch);
        let (phi, sin_phi, cos_phi) = match target.pitch {
            PitchPolicy::Fixed(f) => {
                self.check_fixed_pitch(&p, f)?;
                (f, sin_pref, cos_pref)
            }
            PitchPolicy::Auto { preferred } => {
                self.nearest_reaching_pitch(&p, preferred, sin_pref, cos_pref)
            }
        };
        let pair = self.planar(&p, phi, sin_phi, cos_phi);
        let candidates = Branch::ALL.map(|branch| {
            let joints = Self::branch_joints(&p, &pair, branch);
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
                && let Some(s) = self.search_branch(&p, preferred, branch)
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
        Solver::new(self).solve_near(target, &self.home)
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
        Solver::new(self).solutions_near(target, &self.home)
    }
}
