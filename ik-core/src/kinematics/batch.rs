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

/// The batch status of a lane verdict; `LANE_SCALAR`, `LANE_SEARCH` and `LANE_BRANCHES` get a
/// placeholder that their solver overwrites. A `match`, not a table: it compiles to arithmetic over the lanes.
#[inline(always)]
fn status_of(verdict: u32) -> BatchStatus {
    match verdict {
        LANE_NOT_FINITE => BatchStatus::NotFinite,
        LANE_OUT_OF_REACH => BatchStatus::OutOfReach,
        LANE_TOO_CLOSE => BatchStatus::TooClose,
        LANE_PITCH_INFEASIBLE => BatchStatus::PitchInfeasible,
        LANE_JOINT_LIMIT | LANE_SEARCH | LANE_BRANCHES => BatchStatus::JointLimit,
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
/// A fixed pitch within its window: the branches are tried later, on a block of such lanes
/// (`Branches`), so the lanes the window rules out do not pay for them.
const LANE_BRANCHES: u32 = 8;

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
        Ok(self.columns::<QUEUE_FIXED>(&k, pitch, cols, out))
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
        self.columns::<QUEUE_FIXED>(k, pitch, cols, out)
    }

    /// The batch after its lengths are checked: blocks of [`LANES`] through the lane kernel.
    /// With `QUEUE` at a fixed pitch the branches run on blocks of the lanes within the pitch's
    /// window ([`Self::write_branches`]); without, on every lane of each block (the same answers:
    /// the tests compare the two bit for bit).
    #[inline(always)]
    fn columns<const QUEUE: bool>(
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
        let mut branches = Branches::new();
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
            let Block {
                joints,
                verdict,
                plane,
            } = if QUEUE && k.fixed {
                self.lanes_fixed(k, x, y, z)
            } else if k.fixed {
                self.lanes::<true>(k, x, y, z)
            } else {
                self.lanes::<false>(k, x, y, z)
            };
            let (by_kernel, later) = out.put_block(i, m, &joints, &verdict);
            solved += by_kernel;
            if QUEUE && k.fixed {
                // Every lane is written at the queue's end, which moves on by one where the lane
                // is within the window: no branch on the lane's verdict (random on random
                // targets, so mispredicted: a queue that branched per lane was slower, issue 17).
                for l in 0..m {
                    let e = branches.len;
                    branches.index[e] = i + l;
                    branches.yaw[e] = plane[0][l];
                    branches.r[e] = plane[1][l];
                    branches.h[e] = plane[2][l];
                    branches.len = e + usize::from(verdict[l] == LANE_BRANCHES);
                }
                if branches.len >= LANES {
                    solved += self.write_branches(k, &mut branches, &mut out);
                }
            }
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
        if QUEUE && branches.len > 0 {
            branches.pad();
            solved += self.write_branches(k, &mut branches, &mut out);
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

    /// Tries the branches of the queued fixed-pitch lanes, all at once, and writes their
    /// answers: the branch within the limits nearest home, or a joint limit (the pitch is
    /// finite and within its window, so what `solve_near` reports). Empties `q`; returns how
    /// many were solved. Out of line outside the AVX2 build, so that it is compiled once for its
    /// two callers (the page's wasm is counted in bytes).
    #[cfg_attr(all(feature = "std", target_arch = "x86_64"), inline(always))]
    #[cfg_attr(not(all(feature = "std", target_arch = "x86_64")), inline(never))]
    fn write_branches(
        &self,
        k: &KernelConstants,
        q: &mut Branches,
        out: &mut JointColumns<'_>,
    ) -> usize {
        let mut joints = [[0.0f32; LANES]; 4];
        let mut reached = [false; LANES];
        for l in 0..LANES {
            let (j, d) = self.branches(k, q.yaw[l], q.r[l], q.h[l], k.aim());
            for (c, v) in joints.iter_mut().zip(j) {
                c[l] = v;
            }
            reached[l] = d.is_finite();
        }
        let mut solved = 0;
        let done = q.len.min(LANES);
        // No branch on whether a lane reached (random on random targets): an unreached lane's
        // joints are already NaN (no candidate was taken), and its status is looked up.
        const STATUS: [BatchStatus; 2] = [BatchStatus::JointLimit, BatchStatus::Solved];
        for l in 0..done {
            let j = joints.map(|c| c[l]);
            solved += out.put(q.index[l], j, STATUS[usize::from(reached[l])]);
        }
        q.shift();
        solved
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

/// Fixed-pitch lanes waiting for their branches (`LANE_BRANCHES`), gathered from the kernel's
/// blocks until [`LANES`] are there: each target's place in the batch and its plane (yaw, r, h),
/// as the kernel computed it. Room for two blocks: fewer than [`LANES`] wait between blocks,
/// and a block adds at most [`LANES`] (each of its lanes written past the end, kept or not).
struct Branches {
    index: [usize; 2 * LANES],
    yaw: [f32; 2 * LANES],
    r: [f32; 2 * LANES],
    h: [f32; 2 * LANES],
    len: usize,
}

impl Branches {
    const fn new() -> Self {
        Self {
            index: [0; 2 * LANES],
            yaw: [0.0; 2 * LANES],
            r: [0.0; 2 * LANES],
            h: [0.0; 2 * LANES],
            len: 0,
        }
    }

    /// Drops the first block's lanes (done), moving the rest to the front.
    #[inline(always)]
    fn shift(&mut self) {
        self.index.copy_within(LANES.., 0);
        self.yaw.copy_within(LANES.., 0);
        self.r.copy_within(LANES.., 0);
        self.h.copy_within(LANES.., 0);
        self.len = self.len.saturating_sub(LANES);
    }

    /// Fills the unused lanes with copies of the first (their answers are dropped).
    fn pad(&mut self) {
        for l in self.len..LANES {
            self.yaw[l] = self.yaw[0];
            self.r[l] = self.r[0];
            self.h[l] = self.h[0];
        }
    }
}

/// What the kernel gives for a block: the joints (NaN unless solved), the verdicts, and each
/// lane's plane (yaw, r, h) for the lanes whose branches come later.
struct Block {
    joints: [[f32; LANES]; 4],
    verdict: [u32; LANES],
    plane: [[f32; LANES]; 3],
}

impl Block {
    /// A block whose every lane is out of reach: what the kernel gives for one wholly beyond it,
    /// and where each kernel starts, writing every lane over it.
    const OUT_OF_REACH: Self = Self {
        joints: [[f32::NAN; LANES]; 4],
        verdict: [LANE_OUT_OF_REACH; LANES],
        plane: [[0.0; LANES]; 3],
    };
}

/// Whether the batch queues a fixed pitch's lanes for their branches (`Solver::columns`): on
/// the host, where it takes `ik_count columns-fixed` from 114 to 105 instructions a target and
/// criterion's batch fixed-pitch row from 0.150 to 0.138 of the naive reference (issue 17); not
/// in the page's wasm, where it costs the first load 1 225 B gzipped that its 1 000 000 B budget
/// has no room for (998 452 → 999 677 B); there the fixed-pitch envelope, the one
/// fixed-pitch batch the page runs, keeps the whole-block path (5.3 ms for its 10⁶ samples
/// against a goal of 50 ms).
const QUEUE_FIXED: bool = !cfg!(target_arch = "wasm32");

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

impl KernelConstants {
    /// The policy's pitch as (cos φ, sin φ, φ): where a fixed pitch aims the tool.
    #[inline(always)]
    fn aim(&self) -> (f32, f32, f32) {
        (self.cos_pitch, self.sin_pitch, self.pitch)
    }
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
    ) -> Block {
        let mut out = Block::OUT_OF_REACH;
        if self.all_out_of_reach(k, x, y, z) {
            // The whole block beyond the reach (half the points of a cube about the arm): what
            // the kernel would give, without its thousand instructions.
            return out;
        }
        for l in 0..LANES {
            let lane = self.lane::<FIXED>(k, x[l], y[l], z[l]);
            for (c, v) in out.joints.iter_mut().zip(lane.joints) {
                c[l] = v;
            }
            out.verdict[l] = lane.verdict;
        }
        out
    }

    /// The kernel's first part over one block at a fixed pitch: every verdict but the
    /// branches', and `LANE_BRANCHES` with the plane for the lanes the pitch's window leaves
    /// open. Most random targets are out of a fixed pitch's window (68 % at 0°), so the branches
    /// (three `atan2` and four candidates) run only on blocks of the lanes within it
    /// ([`Self::write_branches`]).
    #[inline(always)]
    fn lanes_fixed(
        &self,
        k: &KernelConstants,
        x: &[f32; LANES],
        y: &[f32; LANES],
        z: &[f32; LANES],
    ) -> Block {
        let mut out = Block::OUT_OF_REACH;
        if self.all_out_of_reach(k, x, y, z) {
            return out;
        }
        for l in 0..LANES {
            let f = self.lane_front::<true>(k, x[l], y[l], z[l]);
            out.verdict[l] = if f.pre == LANE_SOLVED {
                LANE_BRANCHES
            } else {
                f.pre
            };
            out.plane[0][l] = f.yaw;
            out.plane[1][l] = f.r;
            out.plane[2][l] = f.h;
        }
        out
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
        let f = self.lane_front::<FIXED>(k, x, y, z);
        let (best, best_d) = self.branches(k, f.yaw, f.r, f.h, f.aim);
        // Past `pre`, the pitch is finite (and at a fixed pitch within its window): a branch
        // within the limits solves; none is a joint limit at a fixed pitch, else for the search.
        let verdict = if f.pre != LANE_SOLVED {
            f.pre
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

    /// The lane kernel up to the branches: the plane, the pitch to aim the tool at, and every
    /// verdict but the branches' own (`LANE_SOLVED` where they decide).
    #[inline(always)]
    fn lane_front<const FIXED: bool>(&self, k: &KernelConstants, x: f32, y: f32, z: f32) -> Front {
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
        // Every verdict but the branches' own, decided before them: one value a lane carries
        // through the candidates' loop instead of seven masks (fewer registers spilled).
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
        Front {
            yaw,
            r,
            h,
            aim: (cos_phi, sin_phi, phi),
            pre,
        }
    }

    /// The four branches at the pitch `aim` = (cos φ, sin φ, φ) for the plane (yaw, r, h): the
    /// one within the limits nearest home and its distance (infinite when none is).
    #[inline(always)]
    fn branches(
        &self,
        k: &KernelConstants,
        yaw: f32,
        r: f32,
        h: f32,
        aim: (f32, f32, f32),
    ) -> ([f32; 4], f32) {
        let (cos_phi, sin_phi, phi) = aim;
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
        (best, best_d)
    }
}

/// The lane kernel's first part for one lane (`Solver::lane_front`).
#[derive(Clone, Copy)]
struct Front {
    yaw: f32,
    r: f32,
    h: f32,
    /// The pitch the tool aims at, (cos φ, sin φ, φ).
    aim: (f32, f32, f32),
    /// Every verdict but the branches'; `LANE_SOLVED` where they decide.
    pre: u32,
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;
    use crate::Arm;
    use std::format;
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
        let mut next = uniform(0x9e37_79b9);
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
            let base = run(
                n,
                |c, o| solver.columns::<QUEUE_FIXED>(&k, pitch, c, o),
                cols,
            );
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
                assert_same(&wide, &base, &format!("{pitch:?}"));
            }
        }
    }

    /// Uniform numbers in [0, 1] from a fixed seed (xorshift32).
    fn uniform(mut seed: u32) -> impl FnMut() -> f32 {
        move || {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            seed as f32 / u32::MAX as f32
        }
    }

    /// Two batches' answers are the same bits, target by target.
    fn assert_same(a: &Owned, b: &Owned, what: &str) {
        assert_eq!(a.solved, b.solved, "{what}: solved");
        assert_eq!(a.status, b.status, "{what}: statuses");
        for q in 0..4 {
            for i in 0..a.status.len() {
                assert_eq!(
                    a.joints[q][i].to_bits(),
                    b.joints[q][i].to_bits(),
                    "{what}: joint {q} of target {i}"
                );
            }
        }
    }

    /// At a fixed pitch the host queues the lanes within the pitch's window for their branches
    /// and the page's wasm runs the branches on whole blocks: both give the same bits, for
    /// pitches whose windows leave few lanes, many or none open, with odd lanes among them
    /// (NaN, infinite, huge, on the base axis) and a batch that ends in a partial block and a
    /// queue flushed part full. Both builds of each: the baseline and AVX2.
    #[test]
    fn the_fixed_pitch_queue_gives_the_whole_block_answers() {
        let arm = Arm::paper();
        let solver = Solver::new(&arm);
        let n = 4099;
        let mut next = uniform(0x2545_f491);
        let mut xs: Vec<f32> = (0..n).map(|_| next() * 70.0 - 35.0).collect();
        let mut ys: Vec<f32> = (0..n).map(|_| next() * 70.0 - 35.0).collect();
        let zs: Vec<f32> = (0..n).map(|_| next() * 60.0 - 5.0).collect();
        for (i, v) in [(3, f32::NAN), (10, f32::INFINITY), (17, 1e30), (40, -1e20)] {
            xs[i] = v;
        }
        (xs[50], ys[50]) = (0.0, 0.0);
        (xs[51], ys[51]) = (1e-5, 0.0);
        let cols = Columns {
            xs: &xs,
            ys: &ys,
            zs: &zs,
        };
        for deg in [0.0, -45.0, -90.0, 30.0, 90.0, 200.0] {
            let pitch = PitchPolicy::fixed_degrees(deg);
            let k = solver.kernel_constants(pitch);
            let queued = run(n, |c, o| solver.columns::<true>(&k, pitch, c, o), cols);
            let whole = run(n, |c, o| solver.columns::<false>(&k, pitch, c, o), cols);
            assert!(queued.solved > 0 || deg == 200.0, "{deg}°: nothing solved");
            assert_same(&queued, &whole, &format!("{deg}°, baseline"));
            #[cfg(all(feature = "std", target_arch = "x86_64"))]
            if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("popcnt") {
                // SAFETY: AVX2 and POPCNT are there.
                let wide = run(
                    n,
                    |c, o| unsafe { solver.columns_avx2(&k, pitch, c, o) },
                    cols,
                );
                assert_same(&wide, &whole, &format!("{deg}°, AVX2"));
            } else {
                std::eprintln!(
                    "NOT COMPARED: this CPU has no AVX2 or no POPCNT; only the baseline ran"
                );
            }
        }
    }
}
