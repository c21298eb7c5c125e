//! Dexterity: the tool pitches at which the arm reaches a point within its joint limits, exactly.
//!
//! In the arm's vertical plane (r outward from the base axis, h up from the shoulder, cm) let the
//! point lie at distance P from the shoulder in the direction ψ. At tool pitch φ (rad, as
//! [`crate::PitchPolicy`] defines it) the wrist is at w(φ) = (r − L3 cos φ, h − L3 sin φ), so
//!
//! * **the reach window**: |w|² = P² + L3² − 2 L3 P cos(φ − ψ) must lie between the elbow's folded
//!   and stretched lengths, w_min² ≤ |w|² ≤ w_max² (from its range, as the solver's). That is
//!   cos δ_hi ≤ cos(φ − ψ) ≤ cos δ_lo: the arcs δ_lo ≤ |φ − ψ| ≤ δ_hi on either side of ψ, which
//!   meet when δ_lo = 0 and shrink to the single pitch ψ on the outer shell (δ_hi = 0);
//! * **the limits**: inside the window every branch's joints (θ2, θ3, θ4; the base yaw does not
//!   depend on the pitch) are continuous in φ, so whether some branch keeps every joint within
//!   its range changes only at a pitch where a joint sits exactly on a limit. Those pitches have
//!   closed forms, the ones the solver's exact in-limit pitch search builds
//!   (`kinematics/pitch.rs`): an elbow limit fixes |w| (two pitches ψ ± δ), a shoulder limit
//!   fixes the elbow (the wrist where two circles meet), a wrist limit fixes the hand's angle to
//!   the forearm (the elbow where two circles meet), each with its mirror for reaching over. They
//!   are taken for the limits widened by [`crate::arm::LIMIT_SLACK`], because that is what the
//!   limit check accepts.
//!
//! The window's four ends and those limit pitches inside the window (at most 28, each a few
//! square roots) cut the turn into arcs. On each arc membership is constant, so one evaluation at
//! its midpoint — the solver's own joints at that pitch and its own limit check, on every branch
//! whose base angle is in range (front, and reaching over with the base turned by π) — decides
//! the whole arc, and adjacent members merge into closed intervals. A cut whose two arcs both fail
//! is tried itself with the same joints and check: that is how a point reached at exactly one
//! pitch (the outer shell, a limit touched tangentially) keeps its single pitch, an interval of
//! width 0, while an unreachable point has none. Nothing is swept; the ends are as exact as the
//! f32 closed forms. Against a 0.1° sweep of the solver's fixed pitch on seeded random arms and
//! points: in the 3000 cases the tests run, 4 of 10.8 million samples disagree, each within
//! 5.6e-6 rad of an end; in 30 000 (run once), 49 of 108 million, within 3.7e-4 rad (0.021°) —
//! where a nearly straight elbow or a nearly tangent limit makes the boundary ill-conditioned.
//!
//! The reach window is taken exactly: the solver's fixed-pitch check lets a pitch a rounding
//! allowance past it through (about 1e-6 in cos(φ − ψ), which on the outer shell is ±1.4e-3 rad
//! about ψ), so that a pose's own pitch always solves; the set keeps the window's true ends.
//!
//! At the shoulder itself (P ≈ 0) every pitch puts the wrist at |w| = L3; then θ3 and θ4 are
//! constant and θ2 = φ + θ2(0) (θ2 = π − φ − θ2(0) reaching over), so the cuts are the shoulder's
//! limits minus θ2(0).
//!
//! Cost: about 4 100 instructions a point over the page's vertical section of the paper arm, 100 ×
//! 100 (callgrind, bench profile; [`Solver::map_plane`] with auto pitch on the same grid: 2 600),
//! most of it the arc evaluations; `cargo bench -p ik-core --bench ik -- dexterity` times it.
//!
//! Intervals are given within [−π, π] (a set through ±π is two intervals there). Each interval
//! starts at −π or at a cut, so a set has at most [`PitchSet::CAPACITY`] = 28 + 1 = 29.

use crate::arm::LIMIT_SLACK;
use crate::error::IkError;
use crate::joints::Joint;
use crate::kinematics::batch::BatchStatus;
use crate::kinematics::inverse::{Plane, Solver};
use crate::kinematics::pitch::{Candidates, Dir, LimitGeometry, MAX_CANDIDATES};
use crate::kinematics::target::Branch;
use crate::math::{PI, sin_cos, sqrt, wrap_angle};
use crate::workspace::{MapSizeMismatch, PlaneGrid};

/// The reach window's ends added to the limit boundaries: ψ ± δ_lo and ψ ± δ_hi.
const WINDOW_ENDS: usize = 4;

/// Most cuts one point has: the limit boundaries and the window's ends.
const MAX_ENDS: usize = MAX_CANDIDATES + WINDOW_ENDS;

/// Below this distance from the shoulder (cm) the point's direction ψ is undefined; the solver
/// treats every pitch as inside the reach window there.
const AT_SHOULDER_CM: f32 = 1e-6;

const _: () = assert!(PitchSet::CAPACITY == 29, "the module docs state 29");

/// A closed range of tool pitches, `min ≤ max`, both within [−π, π] (rad).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PitchInterval {
    /// Lowest pitch (rad).
    pub min: f32,
    /// Highest pitch (rad).
    pub max: f32,
}

impl PitchInterval {
    /// `max − min` (rad): 0 for a single pitch.
    #[must_use]
    pub fn width(self) -> f32 {
        self.max - self.min
    }

    /// Whether `pitch` (rad, within [−π, π]) lies in the interval.
    #[must_use]
    pub fn contains(self, pitch: f32) -> bool {
        (self.min..=self.max).contains(&pitch)
    }
}

/// The tool pitches at which the arm reaches one point within its limits: disjoint closed
/// intervals in increasing order within [−π, π], at most [`PitchSet::CAPACITY`]. Empty when no
/// pitch reaches; one interval of width 0 when exactly one does.
#[derive(Clone, Copy, Debug)]
pub struct PitchSet {
    intervals: [PitchInterval; PitchSet::CAPACITY],
    len: usize,
}

impl PartialEq for PitchSet {
    fn eq(&self, other: &Self) -> bool {
        self.intervals() == other.intervals()
    }
}

impl PitchSet {
    /// Most intervals a set holds, 29: every interval starts at −π or at one of the at most 28
    /// cuts (24 limit boundaries, the reach window's 4 ends).
    pub const CAPACITY: usize = MAX_ENDS + 1;

    /// No pitch.
    pub const EMPTY: Self = Self {
        intervals: [PitchInterval { min: 0.0, max: 0.0 }; Self::CAPACITY],
        len: 0,
    };

    /// The intervals, disjoint, in increasing order.
    #[must_use]
    pub fn intervals(&self) -> &[PitchInterval] {
        &self.intervals[..self.len]
    }

    /// Whether no pitch reaches (an interval of width 0 is one pitch, not none).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Total width (rad), 0 to 2π: 0 for a point reached at one pitch (and for none; tell them
    /// apart with [`PitchSet::is_empty`]).
    #[must_use]
    pub fn width(&self) -> f32 {
        self.intervals().iter().map(|i| i.width()).sum()
    }

    /// Whether the arm reaches the point at `pitch` (rad, any turn).
    #[must_use]
    pub fn contains(&self, pitch: f32) -> bool {
        let p = wrap_angle(pitch);
        self.intervals().iter().any(|i| i.contains(p))
    }

    /// Appends `[min, max]`, joining it to the last interval when they touch. The caller hands
    /// intervals in increasing order, each starting at −π or at a distinct cut, so the capacity
    /// (one more than the cuts) is never exceeded.
    fn push(&mut self, min: f32, max: f32) {
        if let Some(last) = self.intervals[..self.len].last_mut()
            && min <= last.max
        {
            last.max = last.max.max(max);
            return;
        }
        debug_assert!(self.len < Self::CAPACITY, "more intervals than cuts");
        if self.len < Self::CAPACITY {
            self.intervals[self.len] = PitchInterval { min, max };
            self.len += 1;
        }
    }
}

/// Output of [`Solver::map_dexterity`]: one entry per grid point.
#[derive(Debug)]
pub struct DexterityMap<'a> {
    /// [`BatchStatus::Solved`] where some pitch reaches within the limits; otherwise why not
    /// (out of reach, too close, [`BatchStatus::JointLimit`] when within reach but no pitch keeps
    /// every joint in range).
    pub status: &'a mut [BatchStatus],
    /// Total width of the reaching pitches (rad, 0 to 2π): 0 where exactly one pitch reaches;
    /// NaN where none does.
    pub width: &'a mut [f32],
}

/// What a dexterity map's legend needs besides the per-point values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DexteritySummary {
    /// Points reached at some pitch within the limits.
    pub reachable: usize,
    /// Of those, the points reached at exactly one pitch (width 0).
    pub single_pitch: usize,
    /// The widest total width found (rad); 0 when no point is reachable. The scale's fixed top is
    /// a full turn, 2π.
    pub widest: f32,
}

/// Whether the pitch `d` lies in the reach window, exactly: without the fixed-pitch check's
/// rounding allowance (see the module docs).
#[inline(always)]
fn in_window(p: &Plane, d: Dir) -> bool {
    if p.dist <= AT_SHOULDER_CM {
        return true;
    }
    let cos_u = (d.c * p.r + d.s * p.h) / p.dist;
    cos_u >= p.cos_hi && cos_u <= p.cos_lo
}

/// Sorts the first `n` cuts (angle and direction) by angle: insertion sort, n ≤ [`MAX_ENDS`].
fn sort_cuts(angles: &mut [f32; MAX_ENDS], dirs: &mut [Dir; MAX_ENDS], n: usize) {
    for i in 1..n {
        let (a, d) = (angles[i], dirs[i]);
        let mut j = i;
        while j > 0 && angles[j - 1] > a {
            angles[j] = angles[j - 1];
            dirs[j] = dirs[j - 1];
            j -= 1;
        }
        angles[j] = a;
        dirs[j] = d;
    }
}

impl Solver {
    /// The tool pitches at which the arm reaches `point` (x, y, z cm, base frame) within its joint
    /// limits on any branch, as [`Solver::solutions_near`] judges a fixed pitch from the home
    /// pose (a point on the base axis keeps the home yaw). Exact intervals from closed forms, not
    /// a sweep (see the module docs).
    ///
    /// # Errors
    /// [`IkError::NotFinite`], [`IkError::OutOfReach`] or [`IkError::TooClose`] when no pitch
    /// reaches the point whatever the limits; within reach, a set empty of pitches means the
    /// limits rule every one out.
    pub fn pitch_set(&self, point: [f32; 3]) -> Result<PitchSet, IkError> {
        self.pitch_set_with::<true>(&LimitGeometry::widened(self.arm(), LIMIT_SLACK), point)
    }

    /// [`Solver::pitch_set`] with the slack-widened limit geometry built once (for maps). With
    /// `SKIP_CLEAR` false every pitch is judged in full, for the test that the clear test changes
    /// no set.
    fn pitch_set_with<const SKIP_CLEAR: bool>(
        &self,
        geometry: &LimitGeometry,
        point: [f32; 3],
    ) -> Result<PitchSet, IkError> {
        let p = self.plane(point[0], point[1], point[2], self.arm().home.joints.base)?;
        let open = self.open_branches(&p);
        if !open.iter().any(|&o| o) {
            return Ok(PitchSet::EMPTY);
        }
        // Some open branch keeps every joint in range at this pitch. Where every open branch is
        // clearly outside some range (`Solver::clearly_outside`: one square root and dot products
        // instead of `planar`'s three atan2), none is in range: the same verdict, cheaper.
        let ranges = self.clear_ranges();
        let reaches = |d: Dir, phi: f32| {
            let wr = p.r - self.l3 * d.c;
            let wh = p.h - self.l3 * d.s;
            if SKIP_CLEAR && self.clearly_outside(ranges, d, wr, wh, wr * wr + wh * wh, open) {
                return false;
            }
            let pair = self.planar(&p, phi, d.s, d.c);
            Branch::ALL
                .iter()
                .any(|&b| open[b.index()] && self.in_limits(&self.branch_joints(&p, &pair, b)))
        };
        let mut angles = [0.0f32; MAX_ENDS];
        let mut dirs = [Dir { c: 1.0, s: 0.0 }; MAX_ENDS];
        let mut n = 0;
        let mut cut = |d: Dir| {
            if n < MAX_ENDS {
                angles[n] = d.angle();
                dirs[n] = d;
                n += 1;
            }
        };
        if p.dist > AT_SHOULDER_CM {
            let psi = Dir {
                c: p.r / p.dist,
                s: p.h / p.dist,
            };
            for c in [p.cos_hi, p.cos_lo] {
                let s = sqrt((1.0 - c) * (1.0 + c));
                cut(psi.rotated(c, s));
                cut(psi.rotated(c, -s));
            }
            // A limit boundary outside the window ends nothing (the window's own ends bound
            // those arcs); dropped, it can neither split an arc nor pose as a lone pitch.
            let limits = Candidates::build(geometry, self.l3, p.r, p.h, p.dist);
            for &d in &limits.dirs[..limits.len] {
                if in_window(&p, d) {
                    cut(d);
                }
            }
        } else {
            // θ2 = φ + θ2(0) in front, π − φ − θ2(0) reaching over; θ3 and θ4 fixed.
            let pair = self.planar(&p, 0.0, 0.0, 1.0);
            let s = self.arm().limit(Joint::Shoulder);
            for a in [s.min - LIMIT_SLACK, s.max + LIMIT_SLACK] {
                for zero in [pair.up[0], pair.down[0]] {
                    for phi in [a - zero, PI - a - zero] {
                        let (sin, cos) = sin_cos(wrap_angle(phi));
                        cut(Dir { c: cos, s: sin });
                    }
                }
            }
        }
        if n == 0 {
            return Ok(PitchSet::EMPTY);
        }
        sort_cuts(&mut angles, &mut dirs, n);
        // Membership of the arc after cut i (the last one wraps round to the first).
        let mut arc_in = [false; MAX_ENDS];
        for i in 0..n {
            let (lo, hi) = if i + 1 < n {
                (angles[i], angles[i + 1])
            } else {
                (angles[i], angles[0] + 2.0 * PI)
            };
            if hi > lo {
                let mid = wrap_angle(0.5 * (lo + hi));
                let (s, c) = sin_cos(mid);
                let d = Dir { c, s };
                arc_in[i] = in_window(&p, d) && reaches(d, mid);
            }
        }
        let mut set = PitchSet::EMPTY;
        let wrap_in = arc_in[n - 1];
        if wrap_in && angles[0] > -PI {
            set.push(-PI, angles[0]);
        }
        for i in 0..n {
            let before = if i == 0 { wrap_in } else { arc_in[i - 1] };
            if before || arc_in[i] {
                set.push(angles[i], angles[i]);
            } else {
                // Both arcs fail: the cut itself (in the window, as every cut is) may be the one
                // pitch that reaches.
                if reaches(dirs[i], angles[i]) {
                    set.push(angles[i], angles[i]);
                }
            }
            if arc_in[i] {
                let end = if i + 1 < n { angles[i + 1] } else { PI };
                set.push(angles[i], end);
            }
        }
        Ok(set)
    }

    /// The dexterity map over a planar grid: per point, the total width of the pitches that reach
    /// it within the limits ([`Solver::pitch_set`]).
    ///
    /// # Errors
    /// [`MapSizeMismatch`] when a buffer's length differs from the grid's; nothing is written.
    pub fn map_dexterity(
        &self,
        grid: &PlaneGrid,
        out: DexterityMap<'_>,
    ) -> Result<DexteritySummary, MapSizeMismatch> {
        let n = grid.len();
        for buffer in [out.status.len(), out.width.len()] {
            if buffer != n {
                return Err(MapSizeMismatch { points: n, buffer });
            }
        }
        let geometry = LimitGeometry::widened(self.arm(), LIMIT_SLACK);
        let mut summary = DexteritySummary {
            reachable: 0,
            single_pitch: 0,
            widest: 0.0,
        };
        for j in 0..grid.size[1] {
            for i in 0..grid.size[0] {
                let idx = j * grid.size[0] + i;
                let (status, width) = match self.pitch_set_with::<true>(&geometry, grid.point(i, j))
                {
                    Ok(set) if !set.is_empty() => (BatchStatus::Solved, set.width()),
                    Ok(_) => (BatchStatus::JointLimit, f32::NAN),
                    Err(e) => (BatchStatus::from_error(&e), f32::NAN),
                };
                if status.is_solved() {
                    summary.reachable += 1;
                    summary.single_pitch += usize::from(width == 0.0);
                    summary.widest = summary.widest.max(width);
                }
                out.status[idx] = status;
                out.width[idx] = width;
            }
        }
        Ok(summary)
    }
}

#[cfg(test)]
mod tests;
