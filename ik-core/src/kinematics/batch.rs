//! Batch solving over structure-of-arrays columns, for workspace maps and CSV files.
//!
//! Results are exactly those of [`Solver::solve_near`] from the home pose, target by target. The
//! common case — auto pitch, a reaching pitch within every limit of some branch — runs in a
//! branch-free lane kernel over [`LANES`] targets at a time, which the compiler vectorises
//! (SSE/AVX on the host, simd128 in wasm); lanes the kernel cannot settle fall back to the scalar
//! solver.

use core::fmt;

use crate::arm::LIMIT_SLACK;
use crate::error::IkError;
use crate::kinematics::inverse::{AXIS_EPS_CM, REACH_SLACK, Solver};
use crate::kinematics::target::{PitchPolicy, Target};
use crate::math::{PI, atan2, sin_cos, sqrt, wrap_angle};

mod search;

use search::Pending;

/// Targets processed together by the lane kernel.
pub const LANES: usize = 8;

/// Outcome of one target in a batch, as a small code (the full reason comes from `solve`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[repr(u8)]
pub enum BatchStatus {
    /// Solved within the limits.
    #[default]
    Solved = 0,
    /// A coordinate was NaN or infinite.
    NotFinite = 1,
    /// Beyond the arm's reach.
    OutOfReach = 2,
    /// Too close to the shoulder.
    TooClose = 3,
    /// The fixed pitch cannot reach.
    PitchInfeasible = 4,
    /// Every solution breaks a joint limit.
    JointLimit = 5,
}

impl BatchStatus {
    /// The status of a scalar solve's error.
    #[must_use]
    pub fn from_error(e: &IkError) -> Self {
        match e {
            IkError::NotFinite => Self::NotFinite,
            IkError::OutOfReach { .. } => Self::OutOfReach,
            IkError::TooClose { .. } => Self::TooClose,
            IkError::PitchInfeasible { .. } => Self::PitchInfeasible,
            IkError::JointLimit { .. } => Self::JointLimit,
        }
    }

    /// Whether the target was solved.
    #[must_use]
    pub fn is_solved(self) -> bool {
        self == Self::Solved
    }
}

/// Output columns of a batch solve (rad), one entry per target. Unsolved targets get NaN joints.
#[derive(Debug)]
pub struct JointColumns<'a> {
    /// θ1 per target.
    pub base: &'a mut [f32],
    /// θ2 per target.
    pub shoulder: &'a mut [f32],
    /// θ3 per target.
    pub elbow: &'a mut [f32],
    /// θ4 per target.
    pub wrist_pitch: &'a mut [f32],
    /// Outcome per target.
    pub status: &'a mut [BatchStatus],
}

impl JointColumns<'_> {
    /// Writes target `idx`'s joints and status; 1 when solved, else 0.
    #[inline(always)]
    fn put(&mut self, idx: usize, j: [f32; 4], status: BatchStatus) -> usize {
        self.base[idx] = j[0];
        self.shoulder[idx] = j[1];
        self.elbow[idx] = j[2];
        self.wrist_pitch[idx] = j[3];
        self.status[idx] = status;
        status.is_solved() as usize
    }

    /// Writes a block's first `m` lanes from target `at` on: the kernel's joints (NaN unless
    /// solved) and the status of each verdict (a placeholder for the lanes left for later).
    /// Returns (how many lanes the kernel solved, whether some lane is left for later).
    ///
    /// A whole block's copies are of a fixed length (vector stores); the last, partial block is
    /// written out of line, so that LLVM cannot merge the two into one `memcpy` call of a
    /// variable length, which it did for every block (callgrind, issue 17).
    #[inline(always)]
    fn put_block(
        &mut self,
        at: usize,
        m: usize,
        joints: &[[f32; LANES]; 4],
        verdict: &[u32; LANES],
    ) -> (usize, bool) {
        if m == LANES {
            self.put_lanes::<LANES>(at, joints, verdict)
        } else {
            self.put_part(at, m, joints, verdict)
        }
    }

    /// [`Self::put_block`] for the last block of a batch, `m` < [`LANES`] lanes.
    #[inline(never)]
    #[cold]
    fn put_part(
        &mut self,
        at: usize,
        m: usize,
        joints: &[[f32; LANES]; 4],
        verdict: &[u32; LANES],
    ) -> (usize, bool) {
        let (mut solved, mut later) = (0, false);
        for l in 0..m {
            let (s, t) = self.put_lanes::<1>(at + l, &joints.map(|q| [q[l]]), &[verdict[l]]);
            solved += s;
            later |= t;
        }
        (solved, later)
    }

    /// Writes `M` lanes from target `at` on (see [`Self::put_block`]).
    #[inline(always)]
    fn put_lanes<const M: usize>(
        &mut self,
        at: usize,
        joints: &[[f32; M]; 4],
        verdict: &[u32; M],
    ) -> (usize, bool) {
        // A bit per lane, which compiles to a vector compare and a move of its mask (a sum of
        // the lanes' truths compiled to a shuffle, eight byte extractions and their adds).
        let bits = |f: fn(u32) -> bool| {
            verdict
                .iter()
                .enumerate()
                .fold(0u32, |acc, (l, &v)| acc | (u32::from(f(v)) << l))
        };
        let solved = bits(|v| v == LANE_SOLVED).count_ones();
        let later = bits(|v| (v == LANE_SCALAR) | (v == LANE_SEARCH));
        let [b, s, e, w] = joints;
        let status = &mut self.status[at..at + M];
        if solved as usize == M {
            status.fill(BatchStatus::Solved);
        } else {
            for (st, &v) in status.iter_mut().zip(verdict) {
                *st = status_of(v);
            }
        }
        self.base[at..at + M].copy_from_slice(b);
        self.shoulder[at..at + M].copy_from_slice(s);
        self.elbow[at..at + M].copy_from_slice(e);
        self.wrist_pitch[at..at + M].copy_from_slice(w);
        (solved as usize, later != 0)
    }
}

/// The batch status of a lane verdict; `LANE_SCALAR` and `LANE_SEARCH` get a placeholder that
/// their solver overwrites. A `match`, not a table: it compiles to arithmetic over the lanes.
#[inline(always)]
fn status_of(verdict: u32) -> BatchStatus {
    match verdict {
        LANE_NOT_FINITE => BatchStatus::NotFinite,
        LANE_OUT_OF_REACH => BatchStatus::OutOfReach,
        LANE_TOO_CLOSE => BatchStatus::TooClose,
        LANE_PITCH_INFEASIBLE => BatchStatus::PitchInfeasible,
        LANE_JOINT_LIMIT | LANE_SEARCH => BatchStatus::JointLimit,
        _ => BatchStatus::Solved,
    }
}

/// Columns of unequal length.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LengthMismatch {
    /// Length of the x column, which the others must match.
    pub expected: usize,
    /// The first differing length found.
    pub found: usize,
}

impl fmt::Display for LengthMismatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "batch columns differ in length ({} targets but a column of {}); give every column one entry per target",
            self.expected, self.found
        )
    }
}

impl core::error::Error for LengthMismatch {}

/// One lane's result from the kernel: joints and whether the kernel settled it.
#[derive(Clone, Copy)]
struct Lane {
    joints: [f32; 4],
    /// What the kernel decided: one of the `LANE_*` codes.
    verdict: u32,
}

/// Solved by the kernel; `joints` hold the answer.
const LANE_SOLVED: u32 = 0;
/// Left to the scalar solver.
const LANE_SCALAR: u32 = 1;
/// Not finite, as the scalar solver would report.
const LANE_NOT_FINITE: u32 = 2;
/// Out of reach, as the scalar solver would report.
const LANE_OUT_OF_REACH: u32 = 3;
/// Too close to the shoulder, as the scalar solver would report.
const LANE_TOO_CLOSE: u32 = 4;
/// The fixed pitch cannot reach, as the scalar solver would report.
const LANE_PITCH_INFEASIBLE: u32 = 5;
/// The fixed pitch reaches but no branch is within the limits, as the scalar solver would report.
const LANE_JOINT_LIMIT: u32 = 6;
/// Auto pitch, the reaching pitch breaks a limit on every branch: for the in-limit pitch search
/// over lanes (`batch/search.rs`).
const LANE_SEARCH: u32 = 7;

impl Solver {
    /// Solves every target `(xs[i], ys[i], zs[i])` with one pitch policy, from the home pose.
    /// Returns how many were solved.
    ///
    /// # Errors
    /// [`LengthMismatch`] when the columns differ in length; nothing is written then.
    pub fn solve_columns(
        &self,
        pitch: PitchPolicy,
        xs: &[f32],
        ys: &[f32],
        zs: &[f32],
        out: JointColumns<'_>,
    ) -> Result<usize, LengthMismatch> {
        let n = xs.len();
        for len in [
            ys.len(),
            zs.len(),
            out.base.len(),
            out.shoulder.len(),
            out.elbow.len(),
            out.wrist_pitch.len(),
            out.status.len(),
        ] {
            if len != n {
                return Err(LengthMismatch {
                    expected: n,
                    found: len,
                });
            }
        }
        let k = self.kernel_constants(pitch);
        let cols = Columns { xs, ys, zs };
        #[cfg(all(feature = "std", target_arch = "x86_64"))]
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("popcnt") {
            // SAFETY: the CPU has just been seen to have AVX2 and POPCNT.
            return Ok(unsafe { self.columns_avx2(&k, pitch, cols, out) });
        }
        Ok(self.columns(&k, pitch, cols, out))
    }

    /// [`Self::columns`] compiled for AVX2: eight lanes in one register instead of two of four
    /// (the host build's baseline is SSE2). The same operations in the same order, and no fused
    /// multiply-add (Rust never contracts), so the same bits. POPCNT (on every CPU with AVX2)
    /// counts a block's solved lanes in one instruction.
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    #[target_feature(enable = "avx2,popcnt")]
    fn columns_avx2(
        &self,
        k: &KernelConstants,
        pitch: PitchPolicy,
        cols: Columns<'_>,
        out: JointColumns<'_>,
    ) -> usize {
        self.columns(k, pitch, cols, out)
    }

    /// The batch after its lengths are checked: blocks of [`LANES`] through the lane kernel.
    #[inline(always)]
    fn columns(
        &self,
        k: &KernelConstants,
        pitch: PitchPolicy,
        cols: Columns<'_>,
        mut out: JointColumns<'_>,
    ) -> usize {
        let Columns { xs, ys, zs } = cols;
        let n = xs.len();
        let mut solved = 0;
        let mut pending = Pending::new();
        let mut retry = Pending::new();
        let mut tail = [[0.0f32; LANES]; 3];
        let mut i = 0;
        while i < n {
            let m = LANES.min(n - i);
            // A whole block is read where it lies; the last, partial one from a copy padded
            // with zeros (whose lanes' answers are not written).
            let (x, y, z) = match (
                xs[i..].first_chunk::<LANES>(),
                ys[i..].first_chunk::<LANES>(),
                zs[i..].first_chunk::<LANES>(),
            ) {
                (Some(x), Some(y), Some(z)) => (x, y, z),
                _ => {
                    tail[0][..m].copy_from_slice(&xs[i..]);
                    tail[1][..m].copy_from_slice(&ys[i..]);
                    tail[2][..m].copy_from_slice(&zs[i..]);
                    let [x, y, z] = &tail;
                    (x, y, z)
                }
            };
            // Structure of arrays in and out, one loop over the lanes: the shape LLVM vectorises.
            let (joints, verdict) = if k.fixed {
                self.lanes::<true>(k, x, y, z)
            } else {
                self.lanes::<false>(k, x, y, z)
            };
            let (by_kernel, later) = out.put_block(i, m, &joints, &verdict);
            solved += by_kernel;
            if later {
                // The few lanes the kernel could not settle, one by one, over what was written.
                for l in 0..m {
                    let idx = i + l;
                    match verdict[l] {
                        LANE_SEARCH => {
                            let full = pending.push(idx, x[l], y[l], z[l]);
                            if full {
                                solved += self.write_search(k, &mut pending, &mut retry, &mut out);
                            }
                        }
                        LANE_SCALAR => {
                            let (j, status) = self.scalar_fallback(Target {
                                x: x[l],
                                y: y[l],
                                z: z[l],
                                pitch,
                            });
                            solved += out.put(idx, j, status);
                        }
                        _ => {}
                    }
                }
            }
            i += m;
        }
        if pending.len > 0 {
            pending.pad();
            solved += self.write_search(k, &mut pending, &mut retry, &mut out);
        }
        if retry.len > 0 {
            retry.pad();
            solved += self.write_second(k, &mut retry, &mut out);
        }
        solved
    }

    /// Runs the search's first pass on the pending targets and writes their answers: the
    /// in-limit pose, or a joint limit (what `solve_near` reports when the search finds none);
    /// the targets it has nothing for join `retry`, for the second pass, which runs when
    /// [`LANES`] are there. Empties `pending`; returns how many were solved.
    #[inline(always)]
    fn write_search(
        &self,
        k: &KernelConstants,
        pending: &mut Pending,
        retry: &mut Pending,
        out: &mut JointColumns<'_>,
    ) -> usize {
        let found = self.search_lanes(k, pending, false);
        let mut solved = 0;
        for l in 0..pending.len {
            if found.retry[l] {
                if retry.push(pending.index[l], pending.x[l], pending.y[l], pending.z[l]) {
                    solved += self.write_second(k, retry, out);
                }
                continue;
            }
            solved += self.write_found(k, pending, &found, l, out);
        }
        pending.len = 0;
        solved
    }

    /// Runs the search's second pass on the targets the first had nothing for and writes their
    /// answers. Empties `retry`; returns how many were solved.
    #[inline(always)]
    fn write_second(
        &self,
        k: &KernelConstants,
        retry: &mut Pending,
        out: &mut JointColumns<'_>,
    ) -> usize {
        let found = self.search_lanes(k, retry, true);
        let solved = (0..retry.len)
            .map(|l| self.write_found(k, retry, &found, l, out))
            .sum();
        retry.len = 0;
        solved
    }

    /// Writes lane `l` of a search pass: its pose, none, or the scalar search's answer.
    #[inline(always)]
    fn write_found(
        &self,
        k: &KernelConstants,
        p: &Pending,
        found: &search::Found,
        l: usize,
        out: &mut JointColumns<'_>,
    ) -> usize {
        let (j, status) = if found.unsettled[l] {
            self.search_one(k, p.x[l], p.y[l], p.z[l])
        } else if found.found[l] {
            (
                [0, 1, 2, 3].map(|q| found.joints[q][l]),
                BatchStatus::Solved,
            )
        } else {
            ([f32::NAN; 4], BatchStatus::JointLimit)
        };
        out.put(p.index[l], j, status)
    }

    /// The in-limit pitch search alone, scalar, for a target the kernel settled all but that:
    /// what `solve_near` does after its first pitch, without doing the first part again.
    #[inline(never)]
    fn search_one(&self, k: &KernelConstants, x: f32, y: f32, z: f32) -> ([f32; 4], BatchStatus) {
        let home = &self.arm().home.joints;
        let found = self
            .plane(x, y, z, home.base)
            .ok()
            .and_then(|p| self.constrained(&p, k.preferred, home, None));
        match found {
            Some(s) => (s.joints.to_array(), BatchStatus::Solved),
            None => ([f32::NAN; 4], BatchStatus::JointLimit),
        }
    }

    fn scalar_fallback(&self, t: Target) -> ([f32; 4], BatchStatus) {
        match self.solve_near(t, &self.arm().home.joints) {
            Ok(sol) => (sol.joints.to_array(), BatchStatus::Solved),
            Err(e) => ([f32::NAN; 4], BatchStatus::from_error(&e)),
        }
    }
}

/// The input columns of a batch, of one length.
#[derive(Clone, Copy)]
struct Columns<'a> {
    xs: &'a [f32],
    ys: &'a [f32],
    zs: &'a [f32],
}

/// The relative margin past the reach beyond which a whole block is out of reach without the
/// kernel (`Solver::all_out_of_reach`).
const BEYOND_MARGIN: f32 = 1e-4;

/// Per-batch constants of the lane kernel.
#[derive(Clone, Copy)]
struct KernelConstants {
    fixed: bool,
    /// The policy's pitch as given (the search ranks its candidates against it).
    preferred: f32,
    /// Whether the policy's pitch is finite (else the scalar solver reports it).
    pitch_finite: bool,
    pitch: f32,
    sin_pitch: f32,
    cos_pitch: f32,
    reach_hi: f32,
    reach_lo: f32,
    reach_lo_hand: f32,
    w_max_sq: f32,
    w_min_sq: f32,
    /// `x² + y² + h²` above which a target is certainly beyond `reach_hi` (the reach widened).
    beyond_sq: f32,
    /// (min − slack, max + slack) for the four active joints.
    lo: [f32; 4],
    hi: [f32; 4],
    home: [f32; 4],
}

/// Selects `a` where `c`, else `b` (kept as a function so every lane runs the same instructions).
#[inline(always)]
fn pick(c: bool, a: f32, b: f32) -> f32 {
    if c { a } else { b }
}

impl Solver {
    fn kernel_constants(&self, pitch: PitchPolicy) -> KernelConstants {
        let arm = self.arm();
        let (sin_pitch, cos_pitch) = sin_cos(pitch.angle());
        // Normalised through its sine and cosine, as the scalar solver does.
        let raw = pitch.angle();
        let p = if raw.abs() <= PI {
            raw
        } else {
            atan2(sin_pitch, cos_pitch)
        };
        let slack = REACH_SLACK * (self.w_max + self.l3);
        let mut lo = [0.0; 4];
        let mut hi = [0.0; 4];
        for i in 0..4 {
            lo[i] = arm.limits[i].min - LIMIT_SLACK;
            hi[i] = arm.limits[i].max + LIMIT_SLACK;
        }
        let reach_hi = self.w_max + self.l3 + slack;
        let beyond = reach_hi * (1.0 + BEYOND_MARGIN);
        KernelConstants {
            beyond_sq: beyond * beyond,
            fixed: matches!(pitch, PitchPolicy::Fixed(_)),
            preferred: raw,
            pitch_finite: raw.is_finite(),
            pitch: p,
            sin_pitch,
            cos_pitch,
            reach_hi,
            reach_lo: self.w_min - slack,
            reach_lo_hand: self.l3 - self.w_max - slack,
            w_max_sq: self.w_max * self.w_max,
            w_min_sq: self.w_min * self.w_min,
            lo,
            hi,
            home: arm.home.joints.to_array(),
        }
    }

    /// Whether every lane of a block is certainly out of reach: finite, and beyond `reach_hi`
    /// (the scalar solver's first test after finiteness, so out of reach whatever else: on the
    /// base axis or past the plain formula's range the kernel would hand the lane to the scalar
    /// solver, which says the same). Seen on the squares without a square root, against the
    /// reach widened by 1e-4: thousands of ulps, where the kernel's roots and squares differ from
    /// the plain sum by a few; the lanes within the margin go through the kernel, which decides
    /// them exactly.
    #[inline(always)]
    fn all_out_of_reach(
        &self,
        k: &KernelConstants,
        x: &[f32; LANES],
        y: &[f32; LANES],
        z: &[f32; LANES],
    ) -> bool {
        // The least distance squared over the lanes, a lane counting 0 unless it is finite
        // (`s < 1e30` fails for infinities and NaN). The values are never negative, so their bits
        // order as they do: an integer minimum, which (unlike a float one) the compiler may fold
        // in any order, so it vectorises.
        let mut least = u32::MAX;
        for l in 0..LANES {
            let h = z[l] - self.arm().base_height;
            let s = x[l] * x[l] + y[l] * y[l] + h * h;
            least = least.min(pick(s < 1e30, s, 0.0).to_bits());
        }
        f32::from_bits(least) > k.beyond_sq
    }

    /// [`Self::lane`] over one block of [`LANES`] targets, in columns.
    #[inline(always)]
    fn lanes<const FIXED: bool>(
        &self,
        k: &KernelConstants,
        x: &[f32; LANES],
        y: &[f32; LANES],
        z: &[f32; LANES],
    ) -> ([[f32; LANES]; 4], [u32; LANES]) {
        if self.all_out_of_reach(k, x, y, z) {
            // The whole block beyond the reach (half the points of a cube about the arm): what
            // the kernel would give, without its thousand instructions.
            return ([[f32::NAN; LANES]; 4], [LANE_OUT_OF_REACH; LANES]);
        }
        let mut joints = [[0.0f32; LANES]; 4];
        let mut verdict = [LANE_SCALAR; LANES];
        for l in 0..LANES {
            let lane = self.lane::<FIXED>(k, x[l], y[l], z[l]);
            joints[0][l] = lane.joints[0];
            joints[1][l] = lane.joints[1];
            joints[2][l] = lane.joints[2];
            joints[3][l] = lane.joints[3];
            verdict[l] = lane.verdict;
        }
        (joints, verdict)
    }

    /// The common case of `solve_near(target, home)` without branches: every lane runs the same
    /// instructions, so the loop over lanes vectorises. A lane is `settled` only when the result is
    /// certainly what the scalar solver returns; anything unusual (off-envelope, on the base axis,
    /// a fixed pitch near the edge of its window, no branch within limits at the reaching pitch) is
    /// left to the scalar path.
    ///
    /// `FIXED` is `k.fixed` as a constant, so each policy's kernel leaves out the other's work
    /// (auto never needs the fixed window's tolerance, fixed never the reaching pitch's `atan2`):
    /// the same results, with 10 % fewer instructions per target at a fixed pitch and 1 % fewer
    /// with auto pitch, where the scalar limit search dominates (callgrind, issue 17).
    #[inline(always)]
    fn lane<const FIXED: bool>(&self, k: &KernelConstants, x: f32, y: f32, z: f32) -> Lane {
        let rho = sqrt(x * x + y * y);
        let yaw = atan2(y, x);
        let r = rho;
        let h = z - self.arm().base_height;
        let dist = sqrt(r * r + h * h);
        // `&`, not `&&`: no short-circuit branches, so the lanes stay in step.
        let finite = x.is_finite() & y.is_finite() & z.is_finite();
        // The scalar solver's checks, in its order, on the same arithmetic (its `norm2` is this
        // formula below 1e18; beyond, or on the base axis, the lane goes to the scalar path).
        let plain = (x.abs() < 1e18) & (y.abs() < 1e18) & (h.abs() < 1e18);
        let out_of_reach = dist > k.reach_hi;
        let too_close = (dist + self.l3 < k.reach_lo) | (dist < k.reach_lo_hand);
        let geometric = (rho >= AXIS_EPS_CM) & !out_of_reach & !too_close & (dist > 1e-6) & finite;
        let safe_dist = pick(dist > 1e-6, dist, 1.0);
        let kk = 1.0 / (2.0 * self.l3 * safe_dist);
        let base = safe_dist * safe_dist + self.l3 * self.l3;
        let cos_hi = ((base - k.w_max_sq) * kk).clamp(-1.0, 1.0);
        let cos_lo = ((base - k.w_min_sq) * kk).clamp(-1.0, 1.0);
        let inv = 1.0 / safe_dist;
        let (cos_psi, sin_psi) = (r * inv, h * inv);
        let cos_u = k.cos_pitch * cos_psi + k.sin_pitch * sin_psi;
        let below = cos_u < cos_hi;
        let above = cos_u > cos_lo;
        let interior = !below & !above;
        // The fixed-pitch window test of `Solver::check_fixed_pitch`, on its own arithmetic (so the
        // verdict is the scalar solver's, edge included).
        let cos_u_fixed = k.cos_pitch * r * inv + k.sin_pitch * h * inv;
        let tol = 1e-6
            + 4.0 * f32::EPSILON * (safe_dist * safe_dist + self.l3 * self.l3 + k.w_max_sq)
                / (2.0 * self.l3 * safe_dist);
        let fixed_ok = (cos_u_fixed >= cos_hi - tol) & (cos_u_fixed <= cos_lo + tol);
        let bound = pick(below, cos_hi, cos_lo);
        let sin_u = k.sin_pitch * cos_psi - k.cos_pitch * sin_psi;
        let side = pick(sin_u >= 0.0, 1.0, -1.0);
        let sin_d = side * sqrt(((1.0 - bound) * (1.0 + bound)).max(0.0));
        let cos_b = cos_psi * bound - sin_psi * sin_d;
        let sin_b = sin_psi * bound + cos_psi * sin_d;
        let use_pref = FIXED || interior;
        let cos_phi = pick(use_pref, k.cos_pitch, cos_b);
        let sin_phi = pick(use_pref, k.sin_pitch, sin_b);
        let phi = pick(use_pref, k.pitch, atan2(sin_b, cos_b));
        // Planar two-link solution for the wrist centre (see `inverse`).
        let wr = r - self.l3 * cos_phi;
        let wh = h - self.l3 * sin_phi;
        let c3 = ((wr * wr + wh * wh - self.l1l2_sq) * self.inv_2l1l2).clamp(-1.0, 1.0);
        let s3 = sqrt(((1.0 - c3) * (1.0 + c3)).max(0.0));
        let mag = atan2(s3, c3);
        let line = atan2(wh, wr);
        let kangle = atan2(self.l2 * s3, self.l1 + self.l2 * c3);
        let up2 = line + kangle;
        let down2 = line - kangle;
        let yaw_over = yaw + PI;
        let cands: [[f32; 4]; 4] = [
            [yaw, up2, -mag, phi - up2 + mag],
            [yaw, down2, mag, phi - down2 - mag],
            [yaw_over, PI - up2, mag, -(phi - up2 + mag)],
            [yaw_over, PI - down2, -mag, -(phi - down2 - mag)],
        ];
        // Every verdict but the branches' own, decided here, before the candidates: one value
        // a lane carries through their loop instead of seven masks (fewer registers spilled).
        let pre = if !finite {
            LANE_NOT_FINITE
        } else if !plain | (rho < AXIS_EPS_CM) {
            LANE_SCALAR
        } else if out_of_reach {
            LANE_OUT_OF_REACH
        } else if too_close {
            LANE_TOO_CLOSE
        } else if !geometric {
            LANE_SCALAR
        } else if FIXED & k.pitch_finite & !fixed_ok {
            LANE_PITCH_INFEASIBLE
        } else if !k.pitch_finite {
            LANE_SCALAR
        } else {
            LANE_SOLVED
        };
        let mut best = [f32::NAN; 4];
        let mut best_d = f32::INFINITY;
        for raw in &cands {
            // As the scalar solver: each angle in the turn centred on its joint's range.
            let mut c = [0.0f32; 4];
            for q in 0..4 {
                c[q] = self.centres[q] + wrap_angle(raw[q] - self.centres[q]);
            }
            let inside = (c[0] >= k.lo[0])
                & (c[0] <= k.hi[0])
                & (c[1] >= k.lo[1])
                & (c[1] <= k.hi[1])
                & (c[2] >= k.lo[2])
                & (c[2] <= k.hi[2])
                & (c[3] >= k.lo[3])
                & (c[3] <= k.hi[3]);
            let d0 = wrap_angle(c[0] - k.home[0]);
            let d1 = c[1] - k.home[1];
            let d2 = c[2] - k.home[2];
            let d3 = c[3] - k.home[3];
            let d = d0 * d0 + d1 * d1 + d2 * d2 + d3 * d3;
            let take = inside & (d < best_d);
            best_d = pick(take, d, best_d);
            for q in 0..4 {
                best[q] = pick(take, c[q], best[q]);
            }
        }
        // Past `pre`, the pitch is finite (and at a fixed pitch within its window): a branch
        // within the limits solves; none is a joint limit at a fixed pitch, else for the search.
        let verdict = if pre != LANE_SOLVED {
            pre
        } else if best_d.is_finite() {
            LANE_SOLVED
        } else if FIXED {
            LANE_JOINT_LIMIT
        } else {
            LANE_SEARCH
        };
        // NaN unless solved, as the batch writes them.
        let solved = verdict == LANE_SOLVED;
        Lane {
            joints: best.map(|b| pick(solved, b, f32::NAN)),
            verdict,
        }
    }
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;
    use crate::Arm;
    use std::vec;
    use std::vec::Vec;

    /// Columns of one solve, owned.
    struct Owned {
        joints: [Vec<f32>; 4],
        status: Vec<BatchStatus>,
        solved: usize,
    }

    fn run(
        n: usize,
        f: impl FnOnce(Columns<'_>, JointColumns<'_>) -> usize,
        cols: Columns<'_>,
    ) -> Owned {
        let mut joints: [Vec<f32>; 4] = core::array::from_fn(|_| vec![0.0; n]);
        let mut status = vec![BatchStatus::Solved; n];
        let [b, s, e, w] = &mut joints;
        let solved = f(
            cols,
            JointColumns {
                base: b,
                shoulder: s,
                elbow: e,
                wrist_pitch: w,
                status: &mut status,
            },
        );
        Owned {
            joints,
            status,
            solved,
        }
    }

    /// The AVX2 build of the batch and the baseline one give the same bits for every target
    /// (on a CPU without AVX2 only the baseline runs, and this says so).
    #[test]
    fn the_avx2_batch_is_the_baseline_batch_bit_for_bit() {
        let arm = Arm::paper();
        let solver = Solver::new(&arm);
        let n = 3001;
        let mut seed = 0x9e37_79b9u32;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            seed as f32 / u32::MAX as f32
        };
        let mut xs: Vec<f32> = (0..n).map(|_| next() * 80.0 - 40.0).collect();
        let ys: Vec<f32> = (0..n).map(|_| next() * 80.0 - 40.0).collect();
        let zs: Vec<f32> = (0..n).map(|_| next() * 60.0 - 5.0).collect();
        xs[5] = f32::NAN;
        xs[6] = 1e30;
        let cols = Columns {
            xs: &xs,
            ys: &ys,
            zs: &zs,
        };
        for pitch in [
            PitchPolicy::auto(),
            PitchPolicy::auto_preferring_degrees(30.0),
            PitchPolicy::fixed_degrees(-45.0),
        ] {
            let k = solver.kernel_constants(pitch);
            let base = run(n, |c, o| solver.columns(&k, pitch, c, o), cols);
            assert!(base.solved > n / 20, "{pitch:?}: {}", base.solved);
            #[cfg(all(feature = "std", target_arch = "x86_64"))]
            {
                if !(std::is_x86_feature_detected!("avx2")
                    && std::is_x86_feature_detected!("popcnt"))
                {
                    std::eprintln!(
                        "NOT COMPARED: this CPU has no AVX2 or no POPCNT; only the baseline ran"
                    );
                    continue;
                }
                // SAFETY: AVX2 is there.
                let wide = run(
                    n,
                    |c, o| unsafe { solver.columns_avx2(&k, pitch, c, o) },
                    cols,
                );
                assert_eq!(wide.solved, base.solved, "{pitch:?}");
                assert_eq!(wide.status, base.status, "{pitch:?}");
                for q in 0..4 {
                    for i in 0..n {
                        assert_eq!(
                            wide.joints[q][i].to_bits(),
                            base.joints[q][i].to_bits(),
                            "{pitch:?}, joint {q} of target {i}"
                        );
                    }
                }
            }
        }
    }
}
