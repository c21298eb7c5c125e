//! The workspace the page shows: reachability and sensitivity over two planes through the target
//! (ik-core's [`Solver::map_plane`]) or, as the other map mode, dexterity — how wide a range of
//! tool pitches reaches each point ([`Solver::map_dexterity`]) —, the 3D envelope's rim as dots
//! for the 3D view ([`Solver::map_section`]), and the heatmap's colour scale.
//!
//! Plain data, tested on the host; `ui::workspace` only paints it.

use ik_core::error_model::ErrorModel;
use ik_core::math::{PI, atan2};
use ik_core::{
    Arm, BatchStatus, DexterityMap, EnvelopeGrid, PitchPolicy, PlaneGrid, PlaneMap, Solver,
};

use crate::render::EnvelopeDot;

/// Cells across and up the vertical section: small enough to recompute on every slider step.
pub const VERTICAL_SIZE: [usize; 2] = [96, 60];
/// Cells along each side of the horizontal section.
pub const HORIZONTAL_SIZE: [usize; 2] = [72, 72];
/// Lowest and highest height the vertical section shows (cm).
pub const Z_RANGE: [f32; 2] = [-5.0, 50.0];

/// What the sections' colours say: ik-core's one list of map modes (the lessons name them too).
pub use ik_core::workspace::MapMode;

/// The top of the dexterity scale (°): a range of 180° of tool pitch and more shows in the top
/// colour. (A full turn is possible in principle; on hobby-servo arms the wrist's range keeps it
/// far below.)
pub const DEXTERITY_TOP_DEG: f32 = 180.0;

/// The top of the predicted-error scale (cm RMS): errors of this much and more show in the top
/// colour. Fixed, so colours compare between targets and arms.
pub const PREDICTED_TOP_CM: f32 = 2.0;

/// One computed section.
#[derive(Clone, Debug, PartialEq)]
pub struct Section {
    /// The grid the values lie on.
    pub grid: PlaneGrid,
    /// Per cell, row-major (`i` fastest): combined sensitivity (cm/°), or for a dexterity section
    /// the width of the reaching pitches (°); NaN where unreachable.
    pub values: Vec<f32>,
    /// Reachable cells.
    pub reachable: usize,
    /// Cells reached at exactly one pitch (dexterity sections; 0 otherwise).
    pub single_pitch: usize,
}

impl Section {
    /// Maps `grid` with `pitch`.
    #[must_use]
    pub fn compute(solver: &Solver, grid: PlaneGrid, pitch: PitchPolicy) -> Self {
        let mut status = vec![BatchStatus::default(); grid.len()];
        let mut values = vec![0.0; grid.len()];
        let reachable = solver
            .map_plane(
                &grid,
                pitch,
                PlaneMap {
                    status: &mut status,
                    sensitivity: &mut values,
                },
            )
            .unwrap_or(0);
        Self {
            grid,
            values,
            reachable,
            single_pitch: 0,
        }
    }

    /// The dexterity of `grid`: per cell the total width (°) of the tool pitches that reach it
    /// within the limits, exact intervals from ik-core ([`Solver::pitch_set`]).
    #[must_use]
    pub fn dexterity(solver: &Solver, grid: PlaneGrid) -> Self {
        let mut status = vec![BatchStatus::default(); grid.len()];
        let mut values = vec![0.0; grid.len()];
        let summary = solver
            .map_dexterity(
                &grid,
                DexterityMap {
                    status: &mut status,
                    width: &mut values,
                },
            )
            .ok();
        for v in &mut values {
            *v = v.to_degrees();
        }
        Self {
            grid,
            values,
            reachable: summary.map_or(0, |s| s.reachable),
            single_pitch: summary.map_or(0, |s| s.single_pitch),
        }
    }

    /// The tip error ik-core's error model ([`ErrorModel::HOBBY`]: hobby servos' dead band,
    /// resolution and backlash, the PWM step, gravity sag) predicts over `grid` with `pitch`: RMS
    /// (cm), linearised through the position Jacobian.
    #[must_use]
    pub fn predicted(solver: &Solver, grid: PlaneGrid, pitch: PitchPolicy) -> Self {
        let mut values = vec![0.0; grid.len()];
        let reachable = ErrorModel::HOBBY
            .map_linearised(solver, &grid, pitch, &mut values)
            .unwrap_or(0);
        Self {
            grid,
            values,
            reachable,
            single_pitch: 0,
        }
    }

    /// The value at column `i`, row `j`.
    #[must_use]
    pub fn at(&self, i: usize, j: usize) -> f32 {
        self.values[j * self.grid.size[0] + i]
    }
}

/// The vertical plane through the base axis and the target, `u` pointing out towards the target.
#[must_use]
pub fn vertical_grid(arm: &Arm, target: [f32; 3]) -> PlaneGrid {
    let yaw = if target[0] == 0.0 && target[1] == 0.0 {
        0.0
    } else {
        atan2(target[1], target[0])
    };
    let reach = arm.max_reach() + 2.0;
    PlaneGrid::vertical(yaw, reach, Z_RANGE[0], Z_RANGE[1], VERTICAL_SIZE)
}

/// The horizontal plane at the target's height.
#[must_use]
pub fn horizontal_grid(arm: &Arm, target: [f32; 3]) -> PlaneGrid {
    PlaneGrid::horizontal(target[2], arm.max_reach() + 2.0, HORIZONTAL_SIZE)
}

/// The top of the colour scale (cm/°): the most any pose of `arm` can have, with every joint's
/// lever arm at its longest (base: the full reach; shoulder, elbow, wrist: the links beyond them).
/// Fixed per arm, so colours compare between the sections and between targets.
#[must_use]
pub fn scale_max(arm: &Arm) -> f32 {
    let levers = [
        arm.max_reach(),
        arm.l1 + arm.l2 + arm.l3,
        arm.l2 + arm.l3,
        arm.l3,
    ];
    let per_degree = PI / 180.0;
    levers
        .iter()
        .map(|l| (l * per_degree).powi(2))
        .sum::<f32>()
        .sqrt()
}

/// Section samples (outward × up) of the 3D envelope: about 1.5 cm apart on the paper arm, sparse
/// enough that the arm shows through the cloud.
pub const ENVELOPE_SECTION: [usize; 2] = [49, 32];
/// Base angles the 3D view draws the envelope's rim at, across the base's range.
pub const ENVELOPE_SLICES: usize = 10;

/// The 3D envelope as the view draws it.
#[derive(Clone, Debug, PartialEq)]
pub struct Envelope {
    /// One dot per rim sample per base slice, coloured by sensitivity.
    pub dots: Vec<EnvelopeDot>,
    /// Reachable samples in the section.
    pub reachable: usize,
    /// Samples in the section.
    pub samples: usize,
}

impl Envelope {
    /// The envelope of `solver`'s arm with `pitch`: the section in the arm's own plane, its rim
    /// (reachable samples next to an unreachable one or the grid's edge, the table included)
    /// swept over [`ENVELOPE_SLICES`] base angles; colours on the heatmap's scale `top` (cm/°).
    #[must_use]
    pub fn compute(solver: &Solver, pitch: PitchPolicy, top: f32) -> Self {
        let [nu, nz] = ENVELOPE_SECTION;
        let grid = EnvelopeGrid::for_arm(solver.arm(), [ENVELOPE_SLICES, nu, nz]);
        let n = grid.section_len();
        let mut status = vec![BatchStatus::default(); n];
        let mut values = vec![0.0f32; n];
        let reachable = solver
            .map_section(
                &grid,
                pitch,
                PlaneMap {
                    status: &mut status,
                    sensitivity: &mut values,
                },
            )
            .unwrap_or(0);
        let solved = |i: isize, j: isize| {
            i >= 0
                && j >= 0
                && (i as usize) < nu
                && (j as usize) < nz
                && status[j as usize * nu + i as usize].is_solved()
        };
        let mut rim = Vec::new();
        for j in 0..nz {
            for i in 0..nu {
                let (a, b) = (i as isize, j as isize);
                if solved(a, b)
                    && !(solved(a - 1, b)
                        && solved(a + 1, b)
                        && solved(a, b - 1)
                        && solved(a, b + 1))
                {
                    rim.push((i, j, values[j * nu + i]));
                }
            }
        }
        let mut dots = Vec::with_capacity(rim.len() * ENVELOPE_SLICES);
        for k in 0..ENVELOPE_SLICES {
            for &(i, j, value) in &rim {
                let [r, g, b] = colour(value, top);
                dots.push(EnvelopeDot {
                    position: grid.point(k, i, j),
                    color: crate::render::scene::srgb(
                        u32::from(r) << 16 | u32::from(g) << 8 | u32::from(b),
                        1.0,
                    ),
                });
            }
        }
        Self {
            dots,
            reachable,
            samples: n,
        }
    }
}

/// Stops of the heatmap's ramp (sRGB), low to high: viridis, readable in colour-blind vision
/// and in greyscale on a projector.
pub const RAMP: [[u8; 3]; 5] = [
    [0x44, 0x01, 0x54],
    [0x3b, 0x52, 0x8b],
    [0x21, 0x91, 0x8c],
    [0x5e, 0xc9, 0x62],
    [0xfd, 0xe7, 0x25],
];

/// The colour for `value` on a scale 0..`max`.
#[must_use]
pub fn colour(value: f32, max: f32) -> [u8; 3] {
    let t = (value / max).clamp(0.0, 1.0) * (RAMP.len() - 1) as f32;
    let k = (t.floor() as usize).min(RAMP.len() - 2);
    let f = t - k as f32;
    core::array::from_fn(|c| {
        let (a, b) = (f32::from(RAMP[k][c]), f32::from(RAMP[k + 1][c]));
        (a + (b - a) * f).round() as u8
    })
}

/// The ramp as a CSS gradient, for the legend.
#[must_use]
pub fn css_gradient() -> String {
    let stops: Vec<String> = RAMP
        .iter()
        .map(|[r, g, b]| format!("#{r:02x}{g:02x}{b:02x}"))
        .collect();
    format!("linear-gradient(to right, {})", stops.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vertical_section_through_the_target_reaches_it() {
        let arm = Arm::paper();
        let solver = Solver::new(&arm);
        let target = [20.0, 10.0, 5.0];
        let s = Section::compute(&solver, vertical_grid(&arm, target), PitchPolicy::auto());
        assert!(s.reachable > 0 && s.reachable < s.values.len());
        // The cell nearest the target (outward distance, height) is reachable.
        let outward = (target[0] * target[0] + target[1] * target[1]).sqrt();
        let g = s.grid;
        let i = ((outward + arm.max_reach() + 2.0) / g.step[0]).round() as usize;
        let j = ((target[2] - Z_RANGE[0]) / g.step[1]).round() as usize;
        assert!(s.at(i, j).is_finite());
        for v in s.values.iter().filter(|v| v.is_finite()) {
            assert!(*v > 0.0 && *v <= scale_max(&arm) + 1e-4);
        }
    }

    #[test]
    fn a_fixed_pitch_reaches_less_than_auto() {
        let arm = Arm::paper();
        let solver = Solver::new(&arm);
        let grid = horizontal_grid(&arm, [20.0, 0.0, 5.0]);
        let auto = Section::compute(&solver, grid, PitchPolicy::auto());
        let fixed = Section::compute(&solver, grid, PitchPolicy::fixed_degrees(-90.0));
        assert!(fixed.reachable < auto.reachable);
    }

    #[test]
    fn envelope_rim_lies_on_the_boundary_and_follows_the_pitch_policy() {
        let arm = Arm::paper();
        let solver = Solver::new(&arm);
        let top = scale_max(&arm);
        let auto = Envelope::compute(&solver, PitchPolicy::auto(), top);
        let fixed = Envelope::compute(&solver, PitchPolicy::fixed_degrees(-90.0), top);
        assert!(
            fixed.reachable < auto.reachable,
            "{} vs {}",
            fixed.reachable,
            auto.reachable
        );
        assert!(!auto.dots.is_empty() && auto.dots.len().is_multiple_of(ENVELOPE_SLICES));
        for dot in &auto.dots {
            let [x, y, z] = dot.position;
            // Every dot is reachable and above the table, no farther than the reach allows.
            assert!(z >= 0.0);
            let reach = (x.hypot(y)).hypot(z - arm.base_height);
            assert!(reach <= arm.max_reach() + 1e-3, "{:?}", dot.position);
            assert!(
                solver
                    .solve_near(ik_core::Target::new(x, y, z), &arm.home.joints)
                    .is_ok(),
                "{:?} is a rim dot the solver cannot reach",
                dot.position
            );
        }
        // The outermost rim reaches close to the full reach.
        let far = auto
            .dots
            .iter()
            .map(|d| {
                d.position[0]
                    .hypot(d.position[1])
                    .hypot(d.position[2] - arm.base_height)
            })
            .fold(0.0f32, f32::max);
        assert!(far > arm.max_reach() - 1.5, "{far}");
    }

    #[test]
    fn the_dexterity_section_is_the_pitch_sets_in_degrees() {
        let arm = Arm::paper();
        let solver = Solver::new(&arm);
        let target = [20.0, 0.0, 10.0];
        let grid = vertical_grid(&arm, target);
        let d = Section::dexterity(&solver, grid);
        let auto = Section::compute(&solver, grid, PitchPolicy::auto());
        // Any pitch reaches at least what auto pitch reaches (auto finds one where one exists).
        assert_eq!(d.reachable, auto.reachable);
        assert!(d.reachable > 0);
        // Each cell's width is ik-core's pitch set's, in degrees.
        let mut checked = 0;
        for j in (0..grid.size[1]).step_by(7) {
            for i in (0..grid.size[0]).step_by(9) {
                let v = d.at(i, j);
                match solver.pitch_set(grid.point(i, j)) {
                    Ok(set) if !set.is_empty() => {
                        assert!((v - set.width().to_degrees()).abs() < 1e-3, "{v}");
                        checked += 1;
                    }
                    _ => assert!(v.is_nan()),
                }
            }
        }
        assert!(checked > 10, "{checked}");
        let widest = d
            .values
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .fold(0.0, f32::max);
        assert!(widest > 30.0 && widest <= 360.0, "{widest}");
        assert_eq!(MapMode::from_key("dexterity"), Some(MapMode::Dexterity));
        assert_eq!(MapMode::from_key("nope"), None);
    }

    #[test]
    fn the_predicted_section_is_the_error_model_s() {
        let arm = Arm::paper();
        let solver = Solver::new(&arm);
        let grid = vertical_grid(&arm, [20.0, 0.0, 10.0]);
        let p = Section::predicted(&solver, grid, PitchPolicy::auto());
        let s = Section::compute(&solver, grid, PitchPolicy::auto());
        assert_eq!(p.reachable, s.reachable, "the same points are reached");
        let finite: Vec<f32> = p.values.iter().copied().filter(|v| v.is_finite()).collect();
        assert_eq!(finite.len(), p.reachable);
        let (lo, hi) = finite
            .iter()
            .fold((f32::INFINITY, 0.0f32), |(a, b), v| (a.min(*v), b.max(*v)));
        // Every reached point errs a little; far out, under its own weight, more.
        assert!(lo > 0.0 && hi > 2.0 * lo, "{lo} {hi}");
        assert!(hi < 5.0 * PREDICTED_TOP_CM, "{hi}");
        eprintln!("predicted error over the section: {lo:.3} to {hi:.3} cm");
    }

    #[test]
    fn ramp_ends() {
        assert_eq!(colour(0.0, 1.0), RAMP[0]);
        assert_eq!(colour(1.0, 1.0), RAMP[4]);
        assert_eq!(colour(9.0, 1.0), RAMP[4]);
        assert_eq!(colour(-1.0, 1.0), RAMP[0]);
        assert!(css_gradient().starts_with("linear-gradient(to right, #440154"));
    }
}
