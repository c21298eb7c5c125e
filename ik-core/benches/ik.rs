//! `cargo bench -p ik-core`: the closed form against the `k` crate's Jacobian IK, side by side on the
//! same targets, plus the batch kernel. Criterion times each; a closing table prints success rate,
//! worst tip error and the speed ratio from medians measured in this same run. The `dexterity`
//! group times the dexterity map over a 100 × 100 section and prints its median. With the
//! `error-model` feature, the `error_model` group times the Monte Carlo of 10⁴ samples at one
//! target (the page's goal: ≤ 50 ms in wasm) and the linearised prediction at the same pose.
//!
//! The `floor` group and the table's first row time [`Naive`], a one-branch fixed-pitch closed
//! form written here as the floor reference: what the solver's speed is measured against, never
//! shipped.

use std::hint::black_box;
use std::time::Instant;

use criterion::{Criterion, criterion_group};
use ik_core::{Arm, BatchStatus, DexterityMap, Joints, PitchPolicy, PlaneGrid, Solver, Target};
use k::prelude::*;

#[path = "support/naive.rs"]
mod naive;
use naive::Naive;

const TARGETS: usize = 100_000;
/// Targets per iteration for `k` (it is far slower; the per-solve figure is what matters).
const K_TARGETS: usize = 1_000;
/// Targets over which `k`'s success rate and error are counted.
const K_QUALITY: usize = 10_000;

/// Reachable targets: the tips of random in-limit poses (xorshift, fixed seed: every run the same).
fn targets(arm: &Arm, n: usize) -> Vec<[f32; 3]> {
    let mut seed = 0x2545_f491u32;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 17;
        seed ^= seed << 5;
        seed as f32 / u32::MAX as f32
    };
    let l = arm.limits;
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let mut a = [0.0f32; 4];
        for (i, v) in a.iter_mut().enumerate() {
            *v = l[i].min + next() * (l[i].max - l[i].min);
        }
        let tip = arm.tip(&Joints::new(a[0], a[1], a[2], a[3]));
        if tip[0].hypot(tip[1]) > 0.01 {
            out.push(tip);
        }
    }
    out
}

/// `k`'s chain for the arm, loaded from the URDF that `reachlab urdf` prints.
fn k_chain(arm: &Arm) -> k::SerialChain<f64> {
    let mut urdf = String::new();
    ik_core::urdf::write_urdf(arm, &mut urdf).expect("URDF");
    let path = std::env::temp_dir().join(format!("reachlab-bench-{}.urdf", std::process::id()));
    std::fs::write(&path, urdf).expect("write URDF");
    let chain = k::Chain::<f64>::from_urdf_file(&path).expect("k loads the URDF");
    let _ = std::fs::remove_file(&path);
    let tip = chain.find("tool").expect("tool joint");
    k::SerialChain::from_end(tip)
}

struct KSetup {
    chain: k::SerialChain<f64>,
    solver: k::JacobianIkSolver<f64>,
    constraints: k::Constraints,
    seed: Vec<f64>,
}

impl KSetup {
    fn new(arm: &Arm, solver: k::JacobianIkSolver<f64>) -> Self {
        let chain = k_chain(arm);
        let constraints = k::Constraints {
            rotation_x: false,
            rotation_y: false,
            rotation_z: false,
            ignored_joint_names: vec!["wrist_roll".into()],
            ..Default::default()
        };
        let h = arm.home.joints;
        // Seeded from home (the pose a streaming arm starts in), wrist roll 0.
        let seed = vec![
            h.base as f64,
            h.shoulder as f64,
            h.elbow as f64,
            h.wrist_pitch as f64,
            0.0,
        ];
        Self {
            chain,
            solver,
            constraints,
            seed,
        }
    }

    /// One solve; the tip error (cm) when `k` reports success.
    fn solve(&self, t: [f32; 3]) -> Option<f32> {
        self.chain.set_joint_positions_unchecked(&self.seed);
        let goal = k::Isometry3::translation(
            t[0] as f64 / 100.0,
            t[1] as f64 / 100.0,
            t[2] as f64 / 100.0,
        );
        self.solver
            .solve_with_constraints(&self.chain, &goal, &self.constraints)
            .ok()?;
        let p = self.chain.end_transform().translation.vector;
        let e = ((p.x * 100.0 - t[0] as f64).powi(2)
            + (p.y * 100.0 - t[1] as f64).powi(2)
            + (p.z * 100.0 - t[2] as f64).powi(2))
        .sqrt();
        Some(e as f32)
    }
}

/// A grid over the arm's bounding box (the workspace map's use of the batch), reachable or not.
fn grid(n_side: usize) -> (Vec<f32>, Vec<f32>, Vec<f32>) {
    let (mut xs, mut ys, mut zs) = (vec![], vec![], vec![]);
    for i in 0..n_side {
        for j in 0..n_side {
            for k in 0..n_side {
                let f = |v: usize| v as f32 / (n_side - 1) as f32;
                xs.push(-40.0 + 80.0 * f(i));
                ys.push(-40.0 + 80.0 * f(j));
                zs.push(50.0 * f(k));
            }
        }
    }
    (xs, ys, zs)
}

fn columns(ts: &[[f32; 3]]) -> (Vec<f32>, Vec<f32>, Vec<f32>) {
    (
        ts.iter().map(|t| t[0]).collect(),
        ts.iter().map(|t| t[1]).collect(),
        ts.iter().map(|t| t[2]).collect(),
    )
}

/// The dexterity map (`Solver::map_dexterity`) over the page's vertical section at 100 × 100:
/// 10⁴ points, each an exact pitch set. Criterion's estimate, then the median of 21 runs.
fn bench_dexterity(c: &mut Criterion, arm: &Arm) {
    let solver = Solver::new(arm);
    let grid = PlaneGrid::vertical(0.3, arm.max_reach() + 2.0, -5.0, 50.0, [100, 100]);
    let mut status = vec![BatchStatus::Solved; grid.len()];
    let mut width = vec![0.0f32; grid.len()];
    let mut map = || {
        solver
            .map_dexterity(
                black_box(&grid),
                DexterityMap {
                    status: &mut status,
                    width: &mut width,
                },
            )
            .unwrap()
    };
    let mut g = c.benchmark_group("dexterity");
    g.sample_size(20);
    g.throughput(criterion::Throughput::Elements(grid.len() as u64));
    g.bench_function("map_100x100", |b| b.iter(&mut map));
    g.finish();
    let summary = map();
    let ns = median_ns(21, grid.len(), || {
        black_box(map());
    });
    println!(
        "dexterity map, {} points ({} reachable, {} at one pitch, widest {:.1}°): median {:.2} ms ({ns:.0} ns a point)",
        grid.len(),
        summary.reachable,
        summary.single_pitch,
        summary.widest.to_degrees(),
        ns * grid.len() as f64 / 1e6
    );
}

#[cfg(feature = "error-model")]
fn bench_error_model(c: &mut Criterion, arm: &Arm) {
    use ik_core::error_model::{ErrorModel, MIN_SAMPLES};
    let model = ErrorModel::HOBBY;
    let joints = arm.solve(Target::new(15.0, 5.0, 20.0)).unwrap().joints;
    let mut g = c.benchmark_group("error_model");
    g.sample_size(30);
    g.bench_function("monte_carlo_10k", |b| {
        b.iter(|| model.monte_carlo(arm, black_box(&joints), MIN_SAMPLES, 1))
    });
    g.bench_function("linearised", |b| {
        b.iter(|| model.linearised(arm, black_box(&joints)))
    });
    g.finish();
    let mc_ns = median_ns(31, 1, || {
        black_box(model.monte_carlo(arm, &joints, MIN_SAMPLES, 1));
    });
    let lin_ns = median_ns(1001, 1, || {
        black_box(model.linearised(arm, &joints));
    });
    println!(
        "error model at (15, 5, 20) cm: Monte Carlo of {MIN_SAMPLES} samples median {:.2} ms, linearised {lin_ns:.0} ns",
        mc_ns / 1e6
    );
}

fn bench(c: &mut Criterion) {
    let arm = Arm::paper();
    #[cfg(feature = "error-model")]
    bench_error_model(c, &arm);
    bench_dexterity(c, &arm);
    let solver = Solver::new(&arm);
    let ts = targets(&arm, TARGETS);
    let (xs, ys, zs) = columns(&ts);
    let (gx, gy, gz) = grid(46); // 97 336 points
    let kk = KSetup::new(&arm, k::JacobianIkSolver::default());
    // k's defaults give up after 10 steps; give it 100 (and the same 1 mm tolerance) for fairness.
    let kk100 = KSetup::new(&arm, k::JacobianIkSolver::new(0.001, 0.005, 0.5, 100));
    let mut cols = Columns::new(TARGETS);
    let mut gcols = Columns::new(gx.len());

    let naive = Naive::new(&arm);
    let fixed = PitchPolicy::fixed_degrees(0.0);
    let mut g = c.benchmark_group("floor");
    g.sample_size(20);
    g.throughput(criterion::Throughput::Elements(TARGETS as u64));
    g.bench_function("naive_fixed_pitch", |b| {
        b.iter(|| {
            ts.iter()
                .filter(|t| naive.solve(black_box(**t), black_box(0.0)).is_some())
                .count()
        })
    });
    g.finish();

    let mut g = c.benchmark_group("random_poses");
    g.sample_size(20);
    g.throughput(criterion::Throughput::Elements(TARGETS as u64));
    g.bench_function("arm_solve_auto", |b| {
        b.iter(|| {
            ts.iter()
                .filter(|t| arm.solve(black_box(Target::new(t[0], t[1], t[2]))).is_ok())
                .count()
        })
    });
    g.bench_function("solver_reused_auto", |b| {
        b.iter(|| {
            ts.iter()
                .filter(|t| {
                    solver
                        .solve_near(black_box(Target::new(t[0], t[1], t[2])), &arm.home.joints)
                        .is_ok()
                })
                .count()
        })
    });
    g.bench_function("solver_reused_fixed_pitch", |b| {
        b.iter(|| {
            ts.iter()
                .filter(|t| {
                    solver
                        .solve_near(
                            black_box(Target::new(t[0], t[1], t[2]).with_pitch(fixed)),
                            &arm.home.joints,
                        )
                        .is_ok()
                })
                .count()
        })
    });
    g.bench_function("arm_solve_fixed_pitch", |b| {
        let p = PitchPolicy::fixed_degrees(0.0);
        b.iter(|| {
            ts.iter()
                .filter(|t| {
                    arm.solve(black_box(Target::new(t[0], t[1], t[2]).with_pitch(p)))
                        .is_ok()
                })
                .count()
        })
    });
    g.bench_function("batch_auto", |b| {
        b.iter(|| {
            solver
                .solve_columns(PitchPolicy::auto(), black_box(&xs), &ys, &zs, cols.view())
                .unwrap()
        })
    });
    g.bench_function("batch_fixed_pitch", |b| {
        b.iter(|| {
            solver
                .solve_columns(fixed, black_box(&xs), &ys, &zs, cols.view())
                .unwrap()
        })
    });
    g.finish();

    let mut g = c.benchmark_group("grid");
    g.sample_size(20);
    g.throughput(criterion::Throughput::Elements(gx.len() as u64));
    g.bench_function("batch_auto", |b| {
        b.iter(|| {
            solver
                .solve_columns(PitchPolicy::auto(), black_box(&gx), &gy, &gz, gcols.view())
                .unwrap()
        })
    });
    g.bench_function("batch_fixed_pitch", |b| {
        let p = PitchPolicy::fixed_degrees(0.0);
        b.iter(|| {
            solver
                .solve_columns(p, black_box(&gx), &gy, &gz, gcols.view())
                .unwrap()
        })
    });
    g.finish();

    let mut g = c.benchmark_group("peer");
    g.throughput(criterion::Throughput::Elements(K_TARGETS as u64));
    g.sample_size(10);
    g.bench_function("k_jacobian", |b| {
        b.iter(|| {
            ts[..K_TARGETS]
                .iter()
                .filter(|t| kk.solve(**t).is_some())
                .count()
        })
    });
    g.finish();

    summary(
        &arm,
        &naive,
        &solver,
        &ts,
        [&kk, &kk100],
        &mut cols,
        (&gx, &gy, &gz),
        &mut gcols,
    );
}

/// Owned output columns for the batch.
struct Columns {
    j: [Vec<f32>; 4],
    status: Vec<BatchStatus>,
}

impl Columns {
    fn new(n: usize) -> Self {
        Self {
            j: std::array::from_fn(|_| vec![0.0; n]),
            status: vec![BatchStatus::Solved; n],
        }
    }
    fn view(&mut self) -> ik_core::JointColumns<'_> {
        let [a, b, c, d] = &mut self.j;
        ik_core::JointColumns {
            base: a,
            shoulder: b,
            elbow: c,
            wrist_pitch: d,
            status: &mut self.status,
        }
    }
}

/// Median of `runs` timings of `f`, in nanoseconds per item.
fn median_ns(runs: usize, items: usize, mut f: impl FnMut()) -> f64 {
    let mut v: Vec<f64> = (0..runs)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_nanos() as f64 / items as f64
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v[runs / 2]
}

/// Medians (ns per item) of `rounds` rounds in which every timed job runs once, in turn: on a noisy
/// machine each round's load falls on every row alike, so the ratios hold better than the times.
fn interleaved_medians(rounds: usize, jobs: &mut [(usize, &mut dyn FnMut())]) -> Vec<f64> {
    let mut times = vec![Vec::with_capacity(rounds); jobs.len()];
    for _ in 0..rounds {
        for (t, (items, job)) in times.iter_mut().zip(jobs.iter_mut()) {
            let start = Instant::now();
            job();
            t.push(start.elapsed().as_nanos() as f64 / *items as f64);
        }
    }
    times
        .into_iter()
        .map(|mut v| {
            v.sort_by(f64::total_cmp);
            v[rounds / 2]
        })
        .collect()
}

#[allow(clippy::too_many_arguments)]
fn summary(
    arm: &Arm,
    naive: &Naive,
    solver: &Solver,
    ts: &[[f32; 3]],
    peers: [&KSetup; 2],
    cols: &mut Columns,
    grid: (&[f32], &[f32], &[f32]),
    gcols: &mut Columns,
) {
    let n = ts.len() as f64;
    let home = arm.home.joints;
    let fixed = PitchPolicy::fixed_degrees(0.0);
    // Quality over every target.
    let (mut ok, mut worst) = (0usize, 0.0f32);
    for t in ts {
        if let Ok(s) = solver.solve_near(Target::new(t[0], t[1], t[2]), &home) {
            ok += 1;
            worst = worst.max(ik_core::metrics::euclidean_error(arm.tip(&s.joints), *t));
        }
    }
    let naive_ok = ts
        .iter()
        .filter(|t| naive.solve(**t, 0.0).is_some())
        .count();
    let fixed_ok = ts
        .iter()
        .filter(|t| {
            solver
                .solve_near(Target::new(t[0], t[1], t[2]).with_pitch(fixed), &home)
                .is_ok()
        })
        .count();
    // The peer's quality over the first K_QUALITY targets (it is slow).
    let quality = |kk: &KSetup| {
        let (mut ok, mut worst) = (0usize, 0.0f32);
        for t in &ts[..K_QUALITY] {
            if let Some(e) = kk.solve(*t) {
                ok += 1;
                worst = worst.max(e);
            }
        }
        (ok, worst)
    };
    let [kk, kk100] = peers;
    let (k_ok, k_worst) = quality(kk);
    let (k100_ok, k100_worst) = quality(kk100);
    let (xs, ys, zs) = columns(ts);
    let batch_ok = solver
        .solve_columns(PitchPolicy::auto(), &xs, &ys, &zs, cols.view())
        .unwrap();
    let batch_fixed_ok = solver
        .solve_columns(fixed, &xs, &ys, &zs, cols.view())
        .unwrap();
    let grid_ok = solver
        .solve_columns(PitchPolicy::auto(), grid.0, grid.1, grid.2, gcols.view())
        .unwrap();
    let gn = grid.0.len();
    let mut cols2 = Columns::new(ts.len());
    // Speed: medians of interleaved rounds, all in this process.
    let m = interleaved_medians(
        11,
        &mut [
            (ts.len(), &mut || {
                for t in ts {
                    black_box(naive.solve(black_box(*t), black_box(0.0)));
                }
            }),
            (ts.len(), &mut || {
                for t in ts {
                    black_box(
                        solver
                            .solve_near(black_box(Target::new(t[0], t[1], t[2])), &home)
                            .ok(),
                    );
                }
            }),
            (ts.len(), &mut || {
                for t in ts {
                    let t = Target::new(t[0], t[1], t[2]).with_pitch(fixed);
                    black_box(solver.solve_near(black_box(t), &home).ok());
                }
            }),
            (ts.len(), &mut || {
                for t in ts {
                    black_box(arm.solve(black_box(Target::new(t[0], t[1], t[2]))).ok());
                }
            }),
            (ts.len(), &mut || {
                for t in ts {
                    let t = Target::new(t[0], t[1], t[2]).with_pitch(fixed);
                    black_box(arm.solve(black_box(t)).ok());
                }
            }),
            (ts.len(), &mut || {
                let auto = PitchPolicy::auto();
                black_box(solver.solve_columns(auto, black_box(&xs), &ys, &zs, cols.view())).ok();
            }),
            (ts.len(), &mut || {
                black_box(solver.solve_columns(fixed, black_box(&xs), &ys, &zs, cols2.view())).ok();
            }),
            (gn, &mut || {
                let auto = PitchPolicy::auto();
                let (x, y, z) = grid;
                black_box(solver.solve_columns(auto, black_box(x), y, z, gcols.view())).ok();
            }),
        ],
    );
    let [
        naive_ns,
        near_ns,
        near_fixed_ns,
        solve_ns,
        fixed_ns,
        batch_ns,
        batch_fixed_ns,
        grid_ns,
    ] = m[..]
    else {
        unreachable!()
    };
    let k_ns = median_ns(5, K_TARGETS, || {
        for t in &ts[..K_TARGETS] {
            black_box(kk.solve(*t));
        }
    });
    let k100_ns = median_ns(3, K_TARGETS, || {
        for t in &ts[..K_TARGETS] {
            black_box(kk100.solve(*t));
        }
    });
    println!();
    println!(
        "{} reachable targets (tips of random in-limit poses, fixed seed); medians of 11 interleaved rounds; fixed pitch is 0°",
        ts.len()
    );
    println!(
        "| solver | per target | success | max tip error | × naive (time ratio) | faster than k (10 steps) | faster than k (100 steps) |"
    );
    println!("|---|---|---|---|---|---|---|");
    let pct = |k: usize, n: f64| 100.0 * k as f64 / n;
    let ratios = |ns: f64| {
        format!(
            "{:.2} | {:.0}× | {:.0}×",
            ns / naive_ns,
            k_ns / ns,
            k100_ns / ns
        )
    };
    println!(
        "| naive one-branch fixed-pitch closed form (floor reference, bench only) | {naive_ns:.1} ns | {:.2} % | — | {} |",
        pct(naive_ok, n),
        ratios(naive_ns)
    );
    println!(
        "| ik-core `Solver::solve_near`, auto pitch | {near_ns:.1} ns | {:.2} % | {worst:.1e} cm | {} |",
        pct(ok, n),
        ratios(near_ns)
    );
    println!(
        "| ik-core `Solver::solve_near`, fixed pitch 0° | {near_fixed_ns:.1} ns | {:.2} % | — | {} |",
        pct(fixed_ok, n),
        ratios(near_fixed_ns)
    );
    println!(
        "| ik-core `Arm::solve`, auto pitch | {solve_ns:.1} ns | (as above) | — | {} |",
        ratios(solve_ns)
    );
    println!(
        "| ik-core `Arm::solve`, fixed pitch 0° | {fixed_ns:.1} ns | (as above) | — | {} |",
        ratios(fixed_ns)
    );
    println!(
        "| ik-core `solve_columns`, auto pitch | {batch_ns:.1} ns | {:.2} % | same poses as `solve` | {} |",
        pct(batch_ok, n),
        ratios(batch_ns)
    );
    println!(
        "| ik-core `solve_columns`, fixed pitch 0° | {batch_fixed_ns:.1} ns | {:.2} % | same poses as `solve` | {} |",
        pct(batch_fixed_ok, n),
        ratios(batch_fixed_ns)
    );
    println!(
        "| ik-core `solve_columns`, auto, grid of {gn} points ({:.1} % reachable) | {grid_ns:.1} ns | — | — | {} |",
        pct(grid_ok, gn as f64),
        ratios(grid_ns)
    );
    let kq = K_QUALITY as f64;
    println!(
        "| k 0.32 `JacobianIkSolver::default()` (10 steps) from home | {:.1} µs | {:.2} % | {k_worst:.1e} cm (of successes) | {:.0} | 1× | — |",
        k_ns / 1000.0,
        pct(k_ok, kq),
        k_ns / naive_ns
    );
    println!(
        "| k 0.32 `JacobianIkSolver::new(0.001, 0.005, 0.5, 100)` from home | {:.1} µs | {:.2} % | {k100_worst:.1e} cm (of successes) | {:.0} | — | 1× |",
        k100_ns / 1000.0,
        pct(k100_ok, kq),
        k100_ns / naive_ns
    );
    println!(
        "(k's success and error over the first {K_QUALITY} targets; its time over the first {K_TARGETS})"
    );
}

criterion_group!(benches, bench);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
}
