//! Measurements `cargo xtask bench` takes inside the page's own wasm, so the figures are the ones
//! a browser gets: the workspace envelope at a given size, the dexterity map of a section, the
//! error model's Monte Carlo at one pose, and a
//! Cartesian grid solved point by point for comparison. Exported to JavaScript only in the test-only build (feature
//! `test-hooks`, `cargo xtask dist --hooks`); the page itself never calls them, and the shipped
//! `dist/` does not carry them.

use ik_core::{
    Arm, BatchStatus, DexterityMap, EnvelopeGrid, PitchPolicy, PlaneGrid, PlaneMap, Solver,
};

/// What one envelope measurement found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvelopeRun {
    /// Time to solve the section (ms).
    pub section_ms: f64,
    /// Time to spread it over the volume (ms).
    pub fill_ms: f64,
    /// Samples in the volume.
    pub samples: usize,
    /// Reachable samples in the volume.
    pub reachable: usize,
}

/// Maps the paper arm's envelope on a `size` grid (base × u × z) with `pitch`, timing each half
/// with `clock` (ms).
#[must_use]
pub fn envelope_run(size: [usize; 3], pitch: PitchPolicy, clock: impl Fn() -> f64) -> EnvelopeRun {
    let arm = Arm::paper();
    let solver = Solver::new(&arm);
    let grid = EnvelopeGrid::for_arm(&arm, size);
    let mut status = vec![BatchStatus::Solved; grid.section_len()];
    let mut section = vec![0.0f32; grid.section_len()];
    let mut volume = vec![0.0f32; grid.len()];
    let t0 = clock();
    let _ = solver.map_section(
        &grid,
        pitch,
        PlaneMap {
            status: &mut status,
            sensitivity: &mut section,
        },
    );
    let t1 = clock();
    let reachable = grid.fill(&section, &mut volume).unwrap_or(0);
    let t2 = clock();
    EnvelopeRun {
        section_ms: t1 - t0,
        fill_ms: t2 - t1,
        samples: grid.len(),
        reachable,
    }
}

/// The dexterity map of the paper arm's vertical section through the base, `size` points (the
/// page's map mode on a finer grid). Returns (ms, reachable).
#[must_use]
pub fn dexterity_run(size: [usize; 2], clock: impl Fn() -> f64) -> (f64, usize) {
    let arm = Arm::paper();
    let solver = Solver::new(&arm);
    let reach = arm.max_reach() + 2.0;
    let grid = PlaneGrid::vertical(0.0, reach, -5.0, 50.0, size);
    let mut status = vec![BatchStatus::Solved; grid.len()];
    let mut width = vec![0.0f32; grid.len()];
    let t0 = clock();
    let reachable = solver
        .map_dexterity(
            &grid,
            DexterityMap {
                status: &mut status,
                width: &mut width,
            },
        )
        .map_or(0, |s| s.reachable);
    (clock() - t0, reachable)
}

/// The error model's predicted-error map (linearised through the position Jacobian, the page's
/// "predicted error" mode) of the paper arm's vertical section, `size` points, auto pitch.
/// Returns (ms, reachable).
#[must_use]
pub fn predicted_run(size: [usize; 2], clock: impl Fn() -> f64) -> (f64, usize) {
    let arm = Arm::paper();
    let solver = Solver::new(&arm);
    let reach = arm.max_reach() + 2.0;
    let grid = PlaneGrid::vertical(0.0, reach, -5.0, 50.0, size);
    let mut values = vec![0.0f32; grid.len()];
    let t0 = clock();
    let reachable = ik_core::error_model::ErrorModel::HOBBY
        .map_linearised(&solver, &grid, PitchPolicy::auto(), &mut values)
        .unwrap_or(0);
    (clock() - t0, reachable)
}

/// The error model's Monte Carlo of `samples` draws at one stretched-out pose of the paper arm
/// (what Figure 3's band runs per row). Returns (ms, 95th percentile in cm).
#[must_use]
pub fn monte_carlo_run(samples: usize, clock: impl Fn() -> f64) -> (f64, f32) {
    let arm = Arm::paper();
    let joints = ik_core::Joints::from_degrees([20.0, 30.0, -40.0, -50.0]);
    let t0 = clock();
    let m = ik_core::error_model::ErrorModel::HOBBY.monte_carlo(&arm, &joints, samples, 7);
    (clock() - t0, m.p95_cm)
}

/// The comparison: `n`³ Cartesian points over the arm's reach, each solved on its own (batched,
/// [`Solver::solve_columns`]). Returns (ms, reachable).
#[must_use]
pub fn cartesian_run(n: usize, pitch: PitchPolicy, clock: impl Fn() -> f64) -> (f64, usize) {
    let arm = Arm::paper();
    let solver = Solver::new(&arm);
    let reach = arm.max_reach();
    let at = |i: usize| {
        if n > 1 {
            -reach + 2.0 * reach * i as f32 / (n - 1) as f32
        } else {
            0.0
        }
    };
    let total = n * n * n;
    let (mut xs, mut ys, mut zs) = (
        Vec::with_capacity(total),
        Vec::with_capacity(total),
        Vec::with_capacity(total),
    );
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                xs.push(at(i));
                ys.push(at(j));
                zs.push(arm.base_height + at(k));
            }
        }
    }
    let mut cols = [
        vec![0.0f32; total],
        vec![0.0f32; total],
        vec![0.0f32; total],
        vec![0.0f32; total],
    ];
    let mut status = vec![BatchStatus::Solved; total];
    let [b, s, e, w] = &mut cols;
    let t0 = clock();
    let reachable = solver
        .solve_columns(
            pitch,
            &xs,
            &ys,
            &zs,
            ik_core::JointColumns {
                base: b,
                shoulder: s,
                elbow: e,
                wrist_pitch: w,
                status: &mut status,
            },
        )
        .unwrap_or(0);
    (clock() - t0, reachable)
}

/// The JavaScript exports, in the test-only build only (feature `test-hooks`): the shipped page
/// carries none of them.
#[cfg(feature = "test-hooks")]
mod hook {
    use ik_core::PitchPolicy;
    use wasm_bindgen::prelude::wasm_bindgen;

    use super::{cartesian_run, dexterity_run, envelope_run, monte_carlo_run, predicted_run};

    fn pitch_policy(fixed_deg: f64) -> PitchPolicy {
        if fixed_deg.is_finite() {
            PitchPolicy::fixed_degrees(fixed_deg as f32)
        } else {
            PitchPolicy::auto()
        }
    }

    fn performance_now() -> f64 {
        web_sys::window()
            .and_then(|w| w.performance())
            .map_or(0.0, |p| p.now())
    }

    /// `[section ms, fill ms, samples, reachable]` for the envelope on a `base × u × z` grid; auto
    /// pitch when `fixed_pitch_deg` is NaN.
    #[wasm_bindgen(js_name = benchEnvelope)]
    #[must_use]
    pub fn bench_envelope(base: usize, u: usize, z: usize, fixed_pitch_deg: f64) -> Vec<f64> {
        let run = envelope_run([base, u, z], pitch_policy(fixed_pitch_deg), performance_now);
        vec![
            run.section_ms,
            run.fill_ms,
            run.samples as f64,
            run.reachable as f64,
        ]
    }

    /// `[ms, reachable]` for the dexterity map of a `u × z` vertical section.
    #[wasm_bindgen(js_name = benchDexterity)]
    #[must_use]
    pub fn bench_dexterity(u: usize, z: usize) -> Vec<f64> {
        let (ms, reachable) = dexterity_run([u, z], performance_now);
        vec![ms, reachable as f64]
    }

    /// `[ms, reachable]` for the predicted-error map of a `u × z` vertical section.
    #[wasm_bindgen(js_name = benchPredicted)]
    #[must_use]
    pub fn bench_predicted(u: usize, z: usize) -> Vec<f64> {
        let (ms, reachable) = predicted_run([u, z], performance_now);
        vec![ms, reachable as f64]
    }

    /// `[ms, p95 cm]` for the error model's Monte Carlo of `samples` draws at one pose.
    #[wasm_bindgen(js_name = benchMonteCarlo)]
    #[must_use]
    pub fn bench_monte_carlo(samples: usize) -> Vec<f64> {
        let (ms, p95) = monte_carlo_run(samples, performance_now);
        vec![ms, f64::from(p95)]
    }

    /// `[ms, reachable]` for `n`³ Cartesian points solved one by one; auto pitch when
    /// `fixed_pitch_deg` is NaN.
    #[wasm_bindgen(js_name = benchCartesian)]
    #[must_use]
    pub fn bench_cartesian(n: usize, fixed_pitch_deg: f64) -> Vec<f64> {
        let (ms, reachable) = cartesian_run(n, pitch_policy(fixed_pitch_deg), performance_now);
        vec![ms, reachable as f64]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn envelope_run_counts_what_it_maps() {
        let ticks = core::cell::Cell::new(0.0);
        let clock = || {
            ticks.set(ticks.get() + 1.0);
            ticks.get()
        };
        let run = envelope_run([3, 20, 10], PitchPolicy::auto(), clock);
        assert_eq!(run.samples, 600);
        assert!(run.reachable > 0 && run.reachable < 600 && run.reachable.is_multiple_of(3));
        assert_eq!((run.section_ms, run.fill_ms), (1.0, 1.0));
        let (_, predicted) = predicted_run([20, 20], || 0.0);
        let arm = Arm::paper();
        let solver = Solver::new(&arm);
        let grid = PlaneGrid::vertical(0.0, arm.max_reach() + 2.0, -5.0, 50.0, [20, 20]);
        let page = crate::maps::Section::predicted(&solver, grid, PitchPolicy::auto());
        assert!(
            predicted > 0 && predicted == page.reachable,
            "{predicted} vs {}",
            page.reachable
        );
        let (_, reachable) = cartesian_run(9, PitchPolicy::auto(), || 0.0);
        assert!(reachable > 0 && reachable < 729, "{reachable}");
        let (_, reachable) = dexterity_run([20, 12], || 0.0);
        assert!(reachable > 0 && reachable < 240, "{reachable}");
        let (_, p95) = monte_carlo_run(10_000, || 0.0);
        assert!(p95 > 0.01 && p95 < 2.0, "{p95}");
    }
}
