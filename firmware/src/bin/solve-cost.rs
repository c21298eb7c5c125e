//! What one inverse-kinematics solve costs on the ESP32-C3: a measuring program, separate from
//! the shipped image (`dist/firmware/` never contains it; the `solve-cost` feature gates it).
//!
//! It solves a fixed set of targets with ik-core exactly as the firmware does — the firmware's own
//! ik-core (features `libm` and `proto`, so soft float: the C3's RV32IMC has no FPU and every
//! `f32` operation is a compiler-builtins call), `Solver::solve_near` from a known pose — once per
//! pitch policy the firmware's `G0` offers (auto without `P`, and fixed `P0` and `P-90`), and
//! reads the chip's SYSTIMER (esp-hal's `Instant`, 1 µs) around each batch. It prints over UART0:
//!
//! ```text
//! solve-cost begin targets=10000 seed=0x2545f491
//! solve-cost calibrate instructions=2000000 us=4000      (under -icount shift=1)
//! solve-cost policy=auto n=10000 solved=10000 us=… us-twice=…
//! solve-cost policy=fixed0 …
//! solve-cost policy=fixed-90 …
//! solve-cost end
//! ```
//!
//! `us-twice` is the same batch run twice over, for the check that the figure is linear in the
//! work. On a board these are times. Under QEMU started with `-icount shift=N` each guest
//! instruction advances the virtual clock by exactly 2^N ns and the SYSTIMER model counts that
//! clock, so 1 µs read here is 1 000 / 2^N instructions executed: `us × 1000 / 2^N / n` is
//! instructions per solve (the xtask uses N = 1). The `calibrate` line checks that claim on the
//! spot: a loop of exactly 2 000 000 instructions (one `addi` and one `bnez` per turn, written in
//! assembly so the compiler cannot change it) must read 2 000 × 2^N µs. `cargo xtask bench firmware` builds this, boots it in the
//! emulator, checks both and prints the instructions per solve (README.md, "Proof and figures").
//!
//! The targets are those of `ik-core/examples/ik_count.rs` (the callgrind counts on the host): the
//! tips of random in-limit poses of the paper's arm, the same xorshift generator and seed, the
//! first 10 000 (not its 20 000: they live in the C3's RAM). Their tips are computed here with the
//! device's maths (libm), so they can differ from the host's in the last bits.
//!
//! On any other target (the host) this is an empty stub, so `cargo test`/`clippy --all-targets`
//! stay hardware-free, like `src/main.rs`.

#![cfg_attr(target_os = "none", no_std, no_main)]

/// Host stub: the program only exists on the bare-metal target.
#[cfg(not(target_os = "none"))]
fn main() {}

#[cfg(target_os = "none")]
use esp_backtrace as _;

#[cfg(target_os = "none")]
esp_bootloader_esp_idf::esp_app_desc!();

/// How many targets each batch solves.
#[cfg(target_os = "none")]
const TARGETS: usize = 10_000;
/// `ik_count.rs`'s seed.
#[cfg(target_os = "none")]
const SEED: u32 = 0x2545_f491;
/// Turns of the calibration loop; two instructions each.
#[cfg(target_os = "none")]
const CALIBRATION_TURNS: u32 = 1_000_000;

/// The tips of random in-limit poses, as `ik_count.rs` draws them.
#[cfg(target_os = "none")]
fn targets(arm: &firmware::ik_core::Arm, out: &mut [[f32; 3]]) {
    use firmware::ik_core::{Joints, math};
    let mut seed = SEED;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 17;
        seed ^= seed << 5;
        seed as f32 / u32::MAX as f32
    };
    let l = arm.limits;
    let mut filled = 0;
    while filled < out.len() {
        let mut a = [0.0f32; 4];
        for (i, v) in a.iter_mut().enumerate() {
            *v = l[i].min + next() * (l[i].max - l[i].min);
        }
        let tip = arm.tip(&Joints::new(a[0], a[1], a[2], a[3]));
        if math::hypot(tip[0], tip[1]) > 0.01 {
            out[filled] = tip;
            filled += 1;
        }
    }
}

/// Exactly `2 × turns` instructions: `addi` and `bnez`, `turns` times.
#[cfg(target_os = "none")]
#[inline(never)]
fn two_instructions_a_turn(turns: u32) {
    // SAFETY: plain register arithmetic and a local branch; no memory, no stack.
    unsafe {
        core::arch::asm!(
            "1:",
            "addi {n}, {n}, -1",
            "bnez {n}, 1b",
            n = inout(reg) turns => _,
            options(nomem, nostack),
        );
    }
}

/// Microseconds of SYSTIMER that `f` took.
#[cfg(target_os = "none")]
fn timed(f: impl FnOnce()) -> u64 {
    use esp_hal::time::Instant;
    let start = Instant::now();
    f();
    (Instant::now() - start).as_micros()
}

#[cfg(target_os = "none")]
#[esp_hal::main]
fn main() -> ! {
    use core::hint::black_box;
    use esp_println::println;
    use firmware::ik_core::{Arm, PitchPolicy, Solver, Target};

    let _peripherals = esp_hal::init(esp_hal::Config::default());
    let arm = Arm::paper();
    let solver = Solver::new(&arm);
    let home = arm.home.joints;
    let mut set = [[0.0f32; 3]; TARGETS];
    targets(&arm, &mut set);
    println!("solve-cost begin targets={TARGETS} seed={SEED:#x}");

    let calibration = timed(|| two_instructions_a_turn(black_box(CALIBRATION_TURNS)));
    println!(
        "solve-cost calibrate instructions={} us={calibration}",
        2 * u64::from(CALIBRATION_TURNS)
    );

    let policies = [
        ("auto", PitchPolicy::auto()),
        ("fixed0", PitchPolicy::fixed_degrees(0.0)),
        ("fixed-90", PitchPolicy::fixed_degrees(-90.0)),
    ];
    for (name, pitch) in policies {
        // The firmware's `move_to`: one `solve_near` per target from the pose it holds.
        let batch = |passes: u32| {
            let mut solved = 0usize;
            for _ in 0..passes {
                for t in &set {
                    let target = Target::new(t[0], t[1], t[2]).with_pitch(pitch);
                    let result = solver.solve_near(black_box(target), &home);
                    if black_box(&result).is_ok() {
                        solved += 1;
                    }
                }
            }
            solved
        };
        let mut solved = 0;
        let once = timed(|| solved = batch(1));
        let twice = timed(|| {
            black_box(batch(2));
        });
        println!("solve-cost policy={name} n={TARGETS} solved={solved} us={once} us-twice={twice}");
    }
    println!("solve-cost end");
    loop {
        core::hint::spin_loop();
    }
}
