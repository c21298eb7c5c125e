//! Instruction counts per solve, for callgrind (issue 17). The solves run inside `counted`, so
//!
//! ```text
//! cargo build -p ik-core --profile bench --example ik_count
//! valgrind --tool=callgrind --toggle-collect='*counted*' target/release/examples/ik_count MODE
//! ```
//!
//! counts only them; divide the total by the number of targets it prints. MODE is one of
//! `naive`, `near-auto`, `near-fixed`, `arm-auto` (`Arm::solve`, a `Solver` built per call), `columns-auto`, `columns-fixed`, `columns-grid` (auto
//! pitch over the bench's 46³ grid of the workspace box, reachable or not), `columns-page` (auto
//! pitch over the page bench's 100³ points in the cube of the reach), `dexterity`.

use std::hint::black_box;

use ik_core::{
    Arm, BatchStatus, DexterityMap, JointColumns, Joints, PitchPolicy, PlaneGrid, Solver, Target,
};

#[path = "../benches/support/naive.rs"]
mod naive;

/// Targets counted: the tips of random in-limit poses (the bench's generator and seed).
const TARGETS: usize = 20_000;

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

/// The bench's grid over the arm's bounding box, `n`³ points (x, y in ±40 cm, z in 0–50 cm).
fn box_grid(n: usize) -> (Vec<f32>, Vec<f32>, Vec<f32>) {
    let (mut xs, mut ys, mut zs) = (vec![], vec![], vec![]);
    let f = |v: usize| v as f32 / (n - 1) as f32;
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                xs.push(-40.0 + 80.0 * f(i));
                ys.push(-40.0 + 80.0 * f(j));
                zs.push(50.0 * f(k));
            }
        }
    }
    (xs, ys, zs)
}

/// The page's Cartesian bench (`app/src/bench.rs`, `cartesian_run`): `n`³ points over the cube
/// of the arm's reach about the shoulder.
fn reach_cube(arm: &Arm, n: usize) -> (Vec<f32>, Vec<f32>, Vec<f32>) {
    let reach = arm.max_reach();
    let at = |i: usize| -reach + 2.0 * reach * i as f32 / (n - 1) as f32;
    let (mut xs, mut ys, mut zs) = (vec![], vec![], vec![]);
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                xs.push(at(i));
                ys.push(at(j));
                zs.push(arm.base_height + at(k));
            }
        }
    }
    (xs, ys, zs)
}

/// The region callgrind counts.
#[inline(never)]
fn counted(f: &mut dyn FnMut() -> usize) -> usize {
    f()
}

fn main() {
    let mode = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "near-auto".into());
    let arm = Arm::paper();
    let solver = Solver::new(&arm);
    let home = arm.home.joints;
    let ts = targets(&arm, TARGETS);
    let (xs, ys, zs): (Vec<f32>, Vec<f32>, Vec<f32>) = (
        ts.iter().map(|t| t[0]).collect(),
        ts.iter().map(|t| t[1]).collect(),
        ts.iter().map(|t| t[2]).collect(),
    );
    let mut j: [Vec<f32>; 4] = std::array::from_fn(|_| vec![0.0; TARGETS]);
    let mut status = vec![BatchStatus::Solved; TARGETS];
    let fixed = PitchPolicy::fixed_degrees(0.0);
    let naive = naive::Naive::new(&arm);
    // The dexterity map's items are its grid points.
    let grid = PlaneGrid::vertical(0.3, arm.max_reach() + 2.0, -5.0, 50.0, [100, 100]);
    let mut dex_status = vec![BatchStatus::Solved; grid.len()];
    let mut width = vec![0.0f32; grid.len()];
    let mut columns = |policy: PitchPolicy| {
        let [b, s, e, w] = &mut j;
        let out = JointColumns {
            base: b,
            shoulder: s,
            elbow: e,
            wrist_pitch: w,
            status: &mut status,
        };
        solver
            .solve_columns(policy, black_box(&xs), &ys, &zs, out)
            .unwrap()
    };
    let (items, solved) = match mode.as_str() {
        "naive" => (
            TARGETS,
            counted(&mut || {
                ts.iter()
                    .filter(|t| naive.solve(black_box(**t), black_box(0.0)).is_some())
                    .count()
            }),
        ),
        "near-auto" | "near-fixed" => {
            let pitch = if mode == "near-auto" {
                PitchPolicy::auto()
            } else {
                fixed
            };
            (
                TARGETS,
                counted(&mut || {
                    ts.iter()
                        .filter(|t| {
                            let t = Target::new(t[0], t[1], t[2]).with_pitch(pitch);
                            solver.solve_near(black_box(t), &home).is_ok()
                        })
                        .count()
                }),
            )
        }
        "arm-auto" => (
            TARGETS,
            counted(&mut || {
                ts.iter()
                    .filter(|t| arm.solve(black_box(Target::new(t[0], t[1], t[2]))).is_ok())
                    .count()
            }),
        ),
        "columns-auto" => (TARGETS, counted(&mut || columns(PitchPolicy::auto()))),
        "columns-fixed" => (TARGETS, counted(&mut || columns(fixed))),
        "columns-grid" | "columns-page" => {
            let (gx, gy, gz) = if mode == "columns-grid" {
                box_grid(46)
            } else {
                reach_cube(&arm, 100)
            };
            let n = gx.len();
            let mut g: [Vec<f32>; 4] = std::array::from_fn(|_| vec![0.0; n]);
            let mut st = vec![BatchStatus::Solved; n];
            let [b, s, e, w] = &mut g;
            (
                n,
                counted(&mut || {
                    let out = JointColumns {
                        base: b,
                        shoulder: s,
                        elbow: e,
                        wrist_pitch: w,
                        status: &mut st,
                    };
                    solver
                        .solve_columns(PitchPolicy::auto(), black_box(&gx), &gy, &gz, out)
                        .unwrap()
                }),
            )
        }
        "dexterity" => (
            grid.len(),
            counted(&mut || {
                let out = DexterityMap {
                    status: &mut dex_status,
                    width: &mut width,
                };
                solver
                    .map_dexterity(black_box(&grid), out)
                    .unwrap()
                    .reachable
            }),
        ),
        other => panic!("unknown mode {other}"),
    };
    println!("{mode}: {items} items, {solved} solved");
}
