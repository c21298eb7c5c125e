//! The reachable envelope in 3D, from one section in the arm's own plane.
//!
//! Every pose of this arm lies in the vertical plane its base points along, and the base yaw moves
//! nothing else: the shoulder, elbow and wrist see the same target whatever the yaw. So the set
//! the tip reaches is one planar *section* — signed outward distance `u` along the base's heading
//! (negative: leaning back over the top) against height — swept over the base's range. A sample
//! `(θ, u, z)` of the envelope, base angle θ within its limits, is reachable exactly when `(u, z)`
//! is reachable in the section, and its sensitivity is the section's too (the base's lever arm is
//! `|u|` whatever θ is). [`EnvelopeGrid`] lays the samples out and [`Solver::map_section`] computes
//! the section; [`EnvelopeGrid::fill`] spreads it over the volume.
//!
//! The section is solved with the base held at zero (its limit pinned there), the same solver and
//! pitch policy as everywhere else, so a Cartesian point is reachable by [`Solver::solve`] exactly
//! when one of the two samples that land on it — `(yaw, r, z)` in front, `(yaw + π, −r, z)` over
//! the top — is in the envelope with its base angle in range.

use crate::arm::{Arm, JointLimit};
use crate::joints::Joints;
use crate::kinematics::batch::{BatchStatus, JointColumns, LANES};
use crate::kinematics::inverse::Solver;
use crate::kinematics::target::PitchPolicy;
use crate::math::sin_cos;
use crate::workspace::{MapSizeMismatch, PlaneMap};

/// Targets solved per batch call while mapping a section (stack buffers, no allocation).
const CHUNK: usize = 8 * LANES;

/// Samples of the envelope on a cylindrical grid: base angle × signed outward distance × height.
///
/// Section index `j * size_u + i` (`i` along `u`, fastest); volume index
/// `(k * size_z + j) * size_u + i` with `k` along the base angle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvelopeGrid {
    /// First and last base angle (rad): the base joint's limits.
    pub base: [f32; 2],
    /// First and last signed outward distance (cm), measured from the base axis along the base's
    /// heading.
    pub u: [f32; 2],
    /// Lowest and highest height (cm) above the table.
    pub z: [f32; 2],
    /// Samples along the base angle, `u` and `z`.
    pub size: [usize; 3],
}

impl EnvelopeGrid {
    /// The grid covering everything `arm` could reach above the table (`z ≥ 0`) with every base
    /// angle in its range: `u` over ±(L1 + L2 + L3), `z` up to the shoulder height plus the same.
    #[must_use]
    pub fn for_arm(arm: &Arm, size: [usize; 3]) -> Self {
        let reach = arm.max_reach();
        let base = arm.limits[0];
        Self {
            base: [base.min, base.max],
            u: [-reach, reach],
            z: [0.0, arm.base_height + reach],
            size,
        }
    }

    /// Samples in the section (`u` × `z`).
    #[must_use]
    pub fn section_len(&self) -> usize {
        self.size[1] * self.size[2]
    }

    /// Samples in the volume.
    #[must_use]
    pub fn len(&self) -> usize {
        self.size[0] * self.section_len()
    }

    /// Whether the grid has no samples.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The `i`-th value of `n` spread evenly over `range` (its first value when `n` is 1).
    fn at(range: [f32; 2], n: usize, i: usize) -> f32 {
        if n > 1 {
            range[0] + (range[1] - range[0]) * (i as f32 / (n - 1) as f32)
        } else {
            range[0]
        }
    }

    /// The section sample `(i, j)` as `(u, z)` (cm).
    #[must_use]
    pub fn section_point(&self, i: usize, j: usize) -> [f32; 2] {
        [
            Self::at(self.u, self.size[1], i),
            Self::at(self.z, self.size[2], j),
        ]
    }

    /// The base angle of slice `k` (rad).
    #[must_use]
    pub fn base_angle(&self, k: usize) -> f32 {
        Self::at(self.base, self.size[0], k)
    }

    /// The volume sample `(k, i, j)` in Cartesian coordinates (cm).
    #[must_use]
    pub fn point(&self, k: usize, i: usize, j: usize) -> [f32; 3] {
        let (s, c) = sin_cos(self.base_angle(k));
        let [u, z] = self.section_point(i, j);
        [u * c, u * s, z]
    }

    /// Spreads a section's values (from [`Solver::map_section`] on this grid) over the volume:
    /// every base slice gets the section. Returns the number of reachable (finite) samples.
    ///
    /// # Errors
    /// [`MapSizeMismatch`] when `section` does not have [`Self::section_len`] entries or `volume`
    /// does not have [`Self::len`]; nothing is written then.
    pub fn fill(&self, section: &[f32], volume: &mut [f32]) -> Result<usize, MapSizeMismatch> {
        let per = self.section_len();
        if section.len() != per {
            return Err(MapSizeMismatch {
                points: per,
                buffer: section.len(),
            });
        }
        if volume.len() != self.len() {
            return Err(MapSizeMismatch {
                points: self.len(),
                buffer: volume.len(),
            });
        }
        let reachable = section.iter().filter(|v| v.is_finite()).count();
        if per > 0 {
            for slice in volume.chunks_exact_mut(per) {
                slice.copy_from_slice(section);
            }
        }
        Ok(reachable * self.size[0])
    }
}

impl Solver {
    /// The solver for the section: this arm with its base held at zero.
    fn section_solver(&self) -> Solver {
        let mut arm = *self.arm();
        arm.limits[0] = JointLimit::new(0.0, 0.0);
        arm.home.joints = Joints {
            base: 0.0,
            ..arm.home.joints
        };
        Solver::new(&arm)
    }

    /// Reachability and sensitivity (cm/°, NaN where unreachable) over the envelope's section:
    /// the arm's own vertical plane with the base held, `u` signed along its heading. Solves in
    /// batches ([`Solver::solve_columns`]); returns the number of reachable samples.
    ///
    /// # Errors
    /// [`MapSizeMismatch`] when a buffer's length is not [`EnvelopeGrid::section_len`]; nothing
    /// is written then.
    pub fn map_section(
        &self,
        grid: &EnvelopeGrid,
        pitch: PitchPolicy,
        out: PlaneMap<'_>,
    ) -> Result<usize, MapSizeMismatch> {
        let n = grid.section_len();
        for buffer in [out.status.len(), out.sensitivity.len()] {
            if buffer != n {
                return Err(MapSizeMismatch { points: n, buffer });
            }
        }
        let solver = self.section_solver();
        let arm = solver.arm();
        let nu = grid.size[1].max(1);
        let mut reachable = 0;
        let mut start = 0;
        while start < n {
            let m = CHUNK.min(n - start);
            let mut xs = [0.0f32; CHUNK];
            let ys = [0.0f32; CHUNK];
            let mut zs = [0.0f32; CHUNK];
            for (l, idx) in (start..start + m).enumerate() {
                let [u, z] = grid.section_point(idx % nu, idx / nu);
                xs[l] = u;
                zs[l] = z;
            }
            let mut cols = [[0.0f32; CHUNK]; 4];
            let [base, shoulder, elbow, wrist] = &mut cols;
            let status = &mut out.status[start..start + m];
            reachable += solver
                .solve_columns(
                    pitch,
                    &xs[..m],
                    &ys[..m],
                    &zs[..m],
                    JointColumns {
                        base: &mut base[..m],
                        shoulder: &mut shoulder[..m],
                        elbow: &mut elbow[..m],
                        wrist_pitch: &mut wrist[..m],
                        status,
                    },
                )
                // The chunk's columns are all `m` long.
                .unwrap_or(0);
            for l in 0..m {
                out.sensitivity[start + l] = if out.status[start + l] == BatchStatus::Solved {
                    let joints = Joints::new(base[l], shoulder[l], elbow[l], wrist[l]);
                    arm.sensitivity(&joints).combined
                } else {
                    f32::NAN
                };
            }
            start += m;
        }
        Ok(reachable)
    }
}

#[cfg(test)]
mod tests {
    use std::vec;
    use std::vec::Vec;

    use super::*;
    use crate::kinematics::target::Target;
    use crate::math::{PI, deg};

    const NU: usize = 40;
    const NZ: usize = 30;

    fn section(arm: &Arm, grid: &EnvelopeGrid, pitch: PitchPolicy) -> (Vec<BatchStatus>, Vec<f32>) {
        let mut status = vec![BatchStatus::Solved; grid.section_len()];
        let mut sens = vec![0.0f32; grid.section_len()];
        Solver::new(arm)
            .map_section(
                grid,
                pitch,
                PlaneMap {
                    status: &mut status,
                    sensitivity: &mut sens,
                },
            )
            .unwrap();
        (status, sens)
    }

    /// Whether any of the up to eight neighbours of section sample `(i, j)` differs from it: the
    /// sample lies on the envelope's rim.
    fn on_rim(status: &[BatchStatus], i: usize, j: usize) -> bool {
        let here = status[j * NU + i].is_solved();
        (-1i32..=1).any(|dj| {
            (-1i32..=1).any(|di| {
                let (a, b) = (i as i32 + di, j as i32 + dj);
                (0..NU as i32).contains(&a)
                    && (0..NZ as i32).contains(&b)
                    && status[b as usize * NU + a as usize].is_solved() != here
            })
        })
    }

    /// Every Cartesian sample of the envelope solves with the full solver exactly when the
    /// envelope says so: its own slice (base θ, signed u) or the one facing the other way
    /// (base θ + π, −u) when that base angle is in range. Rounding of r = |(x, y)| may flip a
    /// sample on the rim, and only there.
    #[test]
    fn envelope_agrees_with_the_full_solver() {
        let mut arm;
        let mut total = 0;
        let mut flipped = 0;
        // The paper arm's section is symmetric in u (shoulder 0°–180°, elbow and wrist ±90°);
        // a shoulder that leans back less makes the over-the-top half differ, so that a base range
        // over 180° has samples only the facing-away slice reaches.
        for (limits, shoulder, pitch) in [
            (None, None, PitchPolicy::auto()),
            (None, None, PitchPolicy::fixed_degrees(-90.0)),
            (
                Some((-60.0, 150.0)),
                Some((20.0, 130.0)),
                PitchPolicy::auto(),
            ),
            (
                Some((-60.0, 150.0)),
                Some((0.0, 110.0)),
                PitchPolicy::fixed_degrees(-60.0),
            ),
            (Some((-30.0, 45.0)), None, PitchPolicy::fixed_degrees(-45.0)),
        ] {
            arm = Arm::paper();
            if let Some((lo, hi)) = limits {
                arm.limits[0] = JointLimit::from_degrees(lo, hi);
                arm.home.joints.base = deg(0.5 * (lo + hi));
            }
            if let Some((lo, hi)) = shoulder {
                arm.limits[1] = JointLimit::from_degrees(lo, hi);
                arm.home.joints.shoulder = deg(0.5 * (lo + hi));
            }
            let grid = EnvelopeGrid::for_arm(&arm, [9, NU, NZ]);
            let (status, sens) = section(&arm, &grid, pitch);
            let solver = Solver::new(&arm);
            let base = arm.limits[0];
            let facing = |a: f32| {
                [a - 2.0 * PI, a, a + 2.0 * PI]
                    .into_iter()
                    .any(|b| base.contains(b))
            };
            let mut reached = 0;
            let mut only_over = 0;
            for k in 0..grid.size[0] {
                let over_ok = facing(grid.base_angle(k) + PI);
                for j in 0..NZ {
                    for i in 0..NU {
                        let here = status[j * NU + i].is_solved();
                        assert_eq!(sens[j * NU + i].is_finite(), here);
                        let mirror = status[j * NU + (NU - 1 - i)].is_solved();
                        let envelope = here || (over_ok && mirror);
                        let p = grid.point(k, i, j);
                        let full = solver
                            .solve_near(
                                Target::new(p[0], p[1], p[2]).with_pitch(pitch),
                                &arm.home.joints,
                            )
                            .is_ok();
                        reached += usize::from(full);
                        only_over += usize::from(full && !here);
                        total += 1;
                        if full != envelope {
                            flipped += 1;
                            assert!(
                                on_rim(&status, i, j) || on_rim(&status, NU - 1 - i, j),
                                "{limits:?} {pitch:?}: sample {k},{i},{j} at {p:?} is inside \
                                 the envelope's {envelope} region but the solver says {full}"
                            );
                        }
                    }
                }
            }
            assert!(reached > 200, "{limits:?} {pitch:?}: {reached}");
            if shoulder.is_some() {
                assert!(
                    only_over > 20,
                    "{limits:?} {shoulder:?}: {only_over} reached only facing away"
                );
            }
        }
        std::println!("{flipped} of {total} samples flipped on the rim");
        assert!(flipped * 200 <= total, "{flipped} of {total} flipped");
    }

    /// The batched section is the scalar solver with the base held, sample by sample, across
    /// chunk boundaries.
    #[test]
    fn section_is_the_held_base_solver() {
        let arm = Arm::paper();
        let grid = EnvelopeGrid::for_arm(&arm, [1, 37, 23]);
        for pitch in [PitchPolicy::auto(), PitchPolicy::fixed_degrees(-20.0)] {
            let (status, sens) = section(&arm, &grid, pitch);
            let held = Solver::new(&arm).section_solver();
            for j in 0..23 {
                for i in 0..37 {
                    let [u, z] = grid.section_point(i, j);
                    let got = held.solve_near(
                        Target::new(u, 0.0, z).with_pitch(pitch),
                        &held.arm().home.joints,
                    );
                    let idx = j * 37 + i;
                    match got {
                        Ok(s) => {
                            assert_eq!(status[idx], BatchStatus::Solved, "{u} {z}");
                            assert_eq!(sens[idx], arm.sensitivity(&s.joints).combined);
                        }
                        Err(e) => assert_eq!(status[idx], BatchStatus::from_error(&e), "{u} {z}"),
                    }
                }
            }
        }
    }

    #[test]
    fn fill_spreads_the_section_and_checks_sizes() {
        let arm = Arm::paper();
        let grid = EnvelopeGrid::for_arm(&arm, [4, 3, 2]);
        let section = [1.0, f32::NAN, 2.0, 3.0, f32::NAN, 4.0];
        let mut volume = vec![0.0; 24];
        assert_eq!(grid.fill(&section, &mut volume), Ok(16));
        for slice in volume.chunks(6) {
            assert_eq!(slice[0], 1.0);
            assert!(slice[1].is_nan());
            assert_eq!(slice[5], 4.0);
        }
        assert_eq!(
            grid.fill(&section[..5], &mut volume),
            Err(MapSizeMismatch {
                points: 6,
                buffer: 5
            })
        );
        assert_eq!(
            grid.fill(&section, &mut volume[..23]),
            Err(MapSizeMismatch {
                points: 24,
                buffer: 23
            })
        );
        // The base slices span the base's limits; the section spans ±reach from the table up.
        assert_eq!(grid.base_angle(0), arm.limits[0].min);
        assert_eq!(grid.base_angle(3), arm.limits[0].max);
        assert_eq!(grid.section_point(0, 0), [-arm.max_reach(), 0.0]);
        let p = grid.point(3, 2, 1);
        assert!(
            (p[1] - arm.max_reach()).abs() < 1e-4 && p[0].abs() < 1e-4,
            "{p:?}"
        );
    }
}
