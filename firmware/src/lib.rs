//! Host-testable core of reachlab's ESP32 firmware.
//!
//! This crate is `no_std` and has no hardware dependencies, so `cargo test -p firmware` runs it
//! on the host, and the page compiles it to wasm as its "virtual arm". [`Controller`] is the whole
//! firmware logic: bytes in, servo pulses and replies out (see [`controller`] for its rules);
//! [`storage`] keeps its configuration; the tables and arithmetic below map pulses onto the
//! chip's LEDC (LED PWM) peripheral. The esp-hal binary in `src/main.rs` only wires these to
//! the hardware, and `src/bin/firmware-sim.rs` serves the same controller on a host pty.
//!
//! ```
//! use firmware::{Controller, MemoryStorage, Options};
//! use firmware::ik_core::proto::{self, Chip, HostMessage};
//!
//! let mut arm = Controller::new(MemoryStorage::new(), Options::new(Chip::Virtual));
//! // Soft start: six servos attached 250 ms apart, then home.
//! let mut now = 0;
//! while arm.state() != proto::State::Idle {
//!     arm.tick(now);
//!     now += 20;
//! }
//! let mut frame = [0u8; proto::MAX_FRAME];
//! let n = proto::encode(
//!     &HostMessage::SetJoints { seq: 1, joints: [1000, 9000, 0, 0, 0, 9000], duration_ms: None },
//!     &mut frame,
//! )
//! .unwrap();
//! arm.receive(&frame[..n]);
//! arm.tick(now);
//! // 90 °/s at 50 Hz: the base has moved 1.8° of its 10° (20 µs of pulse).
//! assert!((arm.pulses_us()[0] - 1520.0).abs() < 0.1);
//! ```
//!
//! # Servo signal
//!
//! A hobby servo expects a pulse every [`SERVO_PERIOD_US`] (20 ms, i.e.
//! [`PWM_FREQUENCY_HZ`] = 50 Hz) whose width encodes the target angle, roughly
//! 1000–2000 µs with [`HOME_PULSE_US`] (1500 µs) at the centre. LEDC produces
//! it as a PWM signal whose duty cycle is an integer out of `2^duty_bits`;
//! [`pulse_to_duty`] does that conversion. At the default [`DUTY_BITS`] = 14
//! and 50 Hz one duty step is `20000 / 16384` ≈ 1.22 µs (see
//! [`duty_step_us`]).

#![no_std]
#![warn(missing_docs)]

#[cfg(test)]
extern crate std;

use core::fmt;

pub mod button;
pub mod controller;
pub mod output;
pub mod ports;
pub mod storage;

pub use controller::{Controller, Options};
/// The kinematics, motion and wire-protocol crate the controller is built on.
pub use ik_core;
pub use storage::{MemoryStorage, Storage, StorageError};

/// PWM period of a hobby servo signal, in microseconds (20 ms).
pub const SERVO_PERIOD_US: f32 = 20_000.0;

/// PWM frequency matching [`SERVO_PERIOD_US`], in hertz.
pub const PWM_FREQUENCY_HZ: u32 = 50;

/// LEDC duty resolution used for the servos, in bits (the ESP32-C3 maximum).
pub const DUTY_BITS: u8 = 14;

/// Largest duty resolution [`pulse_to_duty`] accepts: `2^15` is the largest
/// power of two whose full-scale value still fits the `u16` it returns.
pub const MAX_DUTY_BITS: u8 = 15;

/// Pulse width that puts a servo at the centre of its travel, in microseconds.
pub const HOME_PULSE_US: f32 = 1_500.0;

// Compile-time sanity checks of the PWM constants above.
const _: () = {
    assert!(DUTY_BITS >= 1 && DUTY_BITS <= MAX_DUTY_BITS);
    assert!(HOME_PULSE_US > 0.0 && HOME_PULSE_US < SERVO_PERIOD_US);
};

pub use ik_core::Joint;

/// Which GPIO carries the signal of which servo.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ServoPin {
    /// The joint the servo moves.
    pub joint: Joint,
    /// GPIO number on the chip that outputs its PWM signal.
    pub gpio: u8,
}

/// Servo wiring on an ESP32-C3-DevKitM-1, in [`Joint::ALL`] order; LEDC
/// channel `n` drives entry `n`.
///
/// | joint       | GPIO |
/// |-------------|------|
/// | base        | 3    |
/// | shoulder    | 4    |
/// | elbow       | 5    |
/// | wrist pitch | 6    |
/// | wrist roll  | 7    |
/// | gripper     | 10   |
///
/// Avoided on purpose: GPIO 2, 8 and 9 (strapping pins; 8 also drives the
/// board's RGB LED, 9 is the BOOT button), 11–17 (SPI flash and its supply),
/// 18 and 19 (USB D−/D+, the built-in USB-Serial-JTAG used for flashing and
/// logs), 20 and 21 (UART0 RX/TX), and 0 and 1 (the 32 kHz crystal pads, kept
/// free for an optional external RTC crystal). GPIO 4–7 are JTAG pads, but the
/// C3 debugs over USB-Serial-JTAG by default, so they are ordinary GPIOs.
#[rustfmt::skip]
pub const PINS_ESP32C3: [ServoPin; 6] = [
    ServoPin { joint: Joint::Base, gpio: 3 },
    ServoPin { joint: Joint::Shoulder, gpio: 4 },
    ServoPin { joint: Joint::Elbow, gpio: 5 },
    ServoPin { joint: Joint::WristPitch, gpio: 6 },
    ServoPin { joint: Joint::WristRoll, gpio: 7 },
    ServoPin { joint: Joint::Gripper, gpio: 10 },
];

/// Servo wiring on a classic ESP32 DevKitC (ESP32-WROOM-32), in
/// [`Joint::ALL`] order; LEDC channel `n` drives entry `n`.
///
/// | joint       | GPIO |
/// |-------------|------|
/// | base        | 13   |
/// | shoulder    | 25   |
/// | elbow       | 26   |
/// | wrist pitch | 27   |
/// | wrist roll  | 32   |
/// | gripper     | 33   |
///
/// Avoided on purpose: the strapping pins 0, 2, 5, 12 and 15, 6–11 (SPI
/// flash), 1 and 3 (UART0, the USB bridge), 14 (pulses during boot) and 34–39
/// (input only).
#[rustfmt::skip]
pub const PINS_ESP32: [ServoPin; 6] = [
    ServoPin { joint: Joint::Base, gpio: 13 },
    ServoPin { joint: Joint::Shoulder, gpio: 25 },
    ServoPin { joint: Joint::Elbow, gpio: 26 },
    ServoPin { joint: Joint::WristPitch, gpio: 27 },
    ServoPin { joint: Joint::WristRoll, gpio: 32 },
    ServoPin { joint: Joint::Gripper, gpio: 33 },
];

/// The servo wiring of the chip this build is for: [`PINS_ESP32`] when only
/// the `esp32` feature is on, [`PINS_ESP32C3`] otherwise.
#[cfg(all(feature = "esp32", not(feature = "esp32c3")))]
pub const PINS: [ServoPin; 6] = PINS_ESP32;

/// The servo wiring of the chip this build is for: [`PINS_ESP32`] when only
/// the `esp32` feature is on, [`PINS_ESP32C3`] otherwise.
#[cfg(not(all(feature = "esp32", not(feature = "esp32c3"))))]
pub const PINS: [ServoPin; 6] = PINS_ESP32C3;

/// GPIO number that drives `joint` according to [`PINS`].
pub const fn gpio_for(joint: Joint) -> u8 {
    PINS[joint.index()].gpio
}

/// Why a pulse width could not be turned into an LEDC duty value.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum DutyError {
    /// The pulse width was NaN or infinite.
    NonFinitePulse,
    /// The PWM period was NaN, infinite, zero or negative.
    InvalidPeriod {
        /// The rejected period, in microseconds.
        period_us: f32,
    },
    /// The pulse width was negative or longer than the period.
    PulseOutOfRange {
        /// The rejected pulse width, in microseconds.
        pulse_us: f32,
        /// The period it had to fit in, in microseconds.
        period_us: f32,
    },
    /// The duty resolution was outside `1..=MAX_DUTY_BITS`.
    UnsupportedResolution {
        /// The rejected resolution, in bits.
        duty_bits: u8,
    },
}

impl fmt::Display for DutyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            DutyError::NonFinitePulse => f.write_str("servo pulse width is not a finite number"),
            DutyError::InvalidPeriod { period_us } => {
                write!(
                    f,
                    "PWM period {period_us} us is not a positive finite number"
                )
            }
            DutyError::PulseOutOfRange {
                pulse_us,
                period_us,
            } => write!(
                f,
                "servo pulse {pulse_us} us is outside the PWM period 0..={period_us} us"
            ),
            DutyError::UnsupportedResolution { duty_bits } => write!(
                f,
                "duty resolution of {duty_bits} bits is outside 1..={MAX_DUTY_BITS}"
            ),
        }
    }
}

impl core::error::Error for DutyError {}

/// Converts a servo pulse width into an LEDC duty value.
///
/// The result is `pulse_us / period_us * 2^duty_bits`, rounded to the nearest
/// integer with exact halves rounded up, so it is never off by more than half
/// a duty step (see [`duty_step_us`]: ≈ 1.22 µs per step at 14 bits and
/// 20000 µs, so within ≈ 0.61 µs of the request). The arithmetic is done in
/// `f64`, in which the product is exact, so results do not depend on `f32`
/// rounding. For example, the 1500 µs home pulse at 14 bits / 20000 µs is
/// 1228.8 steps and becomes `1229`.
///
/// `pulse_us` may be anywhere in `0.0..=period_us`: `0.0` gives `0` (output
/// held low) and `period_us` gives `2^duty_bits` (output held high), which is
/// how LEDC encodes 100 %.
///
/// # Errors
///
/// - [`DutyError::UnsupportedResolution`] if `duty_bits` is not in
///   `1..=`[`MAX_DUTY_BITS`];
/// - [`DutyError::InvalidPeriod`] if `period_us` is not finite and positive;
/// - [`DutyError::NonFinitePulse`] if `pulse_us` is NaN or infinite;
/// - [`DutyError::PulseOutOfRange`] if `pulse_us` is negative or longer than
///   `period_us`.
pub fn pulse_to_duty(pulse_us: f32, period_us: f32, duty_bits: u8) -> Result<u16, DutyError> {
    if !(1..=MAX_DUTY_BITS).contains(&duty_bits) {
        return Err(DutyError::UnsupportedResolution { duty_bits });
    }
    if !period_us.is_finite() || period_us <= 0.0 {
        return Err(DutyError::InvalidPeriod { period_us });
    }
    if !pulse_us.is_finite() {
        return Err(DutyError::NonFinitePulse);
    }
    if !(0.0..=period_us).contains(&pulse_us) {
        return Err(DutyError::PulseOutOfRange {
            pulse_us,
            period_us,
        });
    }

    let full_scale = f64::from(1u32 << duty_bits);
    let exact = f64::from(pulse_us) * full_scale / f64::from(period_us);
    // `exact` lies in 0..=2^15 (pulse <= period, duty_bits <= 15), so adding
    // one half and truncating rounds to nearest, halves up, and always fits.
    Ok((exact + 0.5) as u16)
}

/// Width of one LEDC duty step in microseconds: `period_us / 2^duty_bits`.
///
/// At 20000 µs and 14 bits this is 1.220703125 µs. `duty_bits` above 31 is
/// treated as 31.
pub fn duty_step_us(period_us: f32, duty_bits: u8) -> f32 {
    let full_scale = f64::from(1u32 << duty_bits.min(31));
    (f64::from(period_us) / full_scale) as f32
}

/// A validated PWM configuration for driving servos: period and duty
/// resolution, checked once so that [`ServoOutput::duty`] only has to check
/// the pulse.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoOutput {
    period_us: f32,
    duty_bits: u8,
}

impl ServoOutput {
    /// The configuration the firmware uses: [`SERVO_PERIOD_US`] and
    /// [`DUTY_BITS`].
    pub const DEFAULT: ServoOutput = ServoOutput {
        period_us: SERVO_PERIOD_US,
        duty_bits: DUTY_BITS,
    };

    /// Checks and stores a period (µs) and duty resolution (bits).
    ///
    /// # Errors
    ///
    /// The same period and resolution errors as [`pulse_to_duty`].
    pub fn new(period_us: f32, duty_bits: u8) -> Result<Self, DutyError> {
        // A zero pulse is always in range, so this checks exactly the
        // period and the resolution.
        pulse_to_duty(0.0, period_us, duty_bits)?;
        Ok(ServoOutput {
            period_us,
            duty_bits,
        })
    }

    /// PWM period in microseconds.
    pub fn period_us(&self) -> f32 {
        self.period_us
    }

    /// Duty resolution in bits.
    pub fn duty_bits(&self) -> u8 {
        self.duty_bits
    }

    /// Duty value meaning "always high": `2^duty_bits`.
    pub fn full_scale(&self) -> u16 {
        1u16 << self.duty_bits
    }

    /// Width of one duty step in microseconds (see [`duty_step_us`]).
    pub fn step_us(&self) -> f32 {
        duty_step_us(self.period_us, self.duty_bits)
    }

    /// Duty value for a pulse of `pulse_us` microseconds (see
    /// [`pulse_to_duty`] for the rounding).
    ///
    /// # Errors
    ///
    /// [`DutyError::NonFinitePulse`] or [`DutyError::PulseOutOfRange`].
    pub fn duty(&self, pulse_us: f32) -> Result<u16, DutyError> {
        pulse_to_duty(pulse_us, self.period_us, self.duty_bits)
    }
}

impl Default for ServoOutput {
    fn default() -> Self {
        ServoOutput::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::string::ToString;

    fn duty(pulse_us: f32) -> Result<u16, DutyError> {
        pulse_to_duty(pulse_us, SERVO_PERIOD_US, DUTY_BITS)
    }

    #[test]
    fn home_pulse_rounds_to_nearest_step() {
        // 1500 / 20000 * 16384 = 1228.8
        assert_eq!(duty(HOME_PULSE_US), Ok(1229));
    }

    #[test]
    fn usual_servo_range() {
        // 819.2 and 1638.4
        assert_eq!(duty(1000.0), Ok(819));
        assert_eq!(duty(2000.0), Ok(1638));
        // 500 / 20000 * 16384 = 409.6, 2500 -> 2048 exactly
        assert_eq!(duty(500.0), Ok(410));
        assert_eq!(duty(2500.0), Ok(2048));
    }

    #[test]
    fn ends_of_the_period() {
        assert_eq!(duty(0.0), Ok(0));
        assert_eq!(duty(-0.0), Ok(0));
        assert_eq!(duty(SERVO_PERIOD_US), Ok(16384));
    }

    #[test]
    fn halves_round_up() {
        // 625/1024 us is exactly half of a 1.220703125 us step.
        assert_eq!(duty(625.0 / 1024.0), Ok(1));
        // 1.5 steps
        assert_eq!(duty(3.0 * 625.0 / 1024.0), Ok(2));
        // just below half a step
        assert_eq!(duty(0.6), Ok(0));
    }

    #[test]
    fn error_is_at_most_half_a_step() {
        let step = duty_step_us(SERVO_PERIOD_US, DUTY_BITS);
        let mut pulse = 0.0f32;
        while pulse <= 3000.0 {
            let d = duty(pulse).unwrap();
            let back = f32::from(d) * step;
            assert!((back - pulse).abs() <= step / 2.0 + 1e-3, "{pulse} -> {d}");
            pulse += 0.37;
        }
    }

    #[test]
    fn duty_is_monotonic() {
        let mut last = 0;
        for tenth in 0..=200_000u32 {
            let d = duty(tenth as f32 / 10.0).unwrap();
            assert!(d >= last);
            last = d;
        }
        assert_eq!(last, 16384);
    }

    #[test]
    fn step_is_about_1_22_us() {
        let step = duty_step_us(SERVO_PERIOD_US, DUTY_BITS);
        assert_eq!(step, 625.0 / 512.0); // 1.220703125, exact in f32
        assert_eq!(duty_step_us(20_000.0, 10), 19.531_25);
        assert!(duty_step_us(1.0, 200) > 0.0);
    }

    #[test]
    fn other_resolutions() {
        assert_eq!(pulse_to_duty(1500.0, 20_000.0, 1), Ok(0));
        assert_eq!(pulse_to_duty(10_000.0, 20_000.0, 1), Ok(1));
        assert_eq!(pulse_to_duty(20_000.0, 20_000.0, 1), Ok(2));
        assert_eq!(pulse_to_duty(1500.0, 20_000.0, 10), Ok(77)); // 76.8
        assert_eq!(pulse_to_duty(20_000.0, 20_000.0, MAX_DUTY_BITS), Ok(32768));
        // 333 Hz digital-servo period
        assert_eq!(pulse_to_duty(1500.0, 3000.0, 14), Ok(8192));
    }

    #[test]
    fn rejects_non_finite_pulses() {
        for pulse in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            assert_eq!(duty(pulse), Err(DutyError::NonFinitePulse));
        }
    }

    #[test]
    fn rejects_pulses_outside_the_period() {
        for pulse in [-0.001, -1500.0, 20_000.5, 1.0e9] {
            assert_eq!(
                duty(pulse),
                Err(DutyError::PulseOutOfRange {
                    pulse_us: pulse,
                    period_us: SERVO_PERIOD_US
                })
            );
        }
    }

    #[test]
    fn rejects_bad_periods() {
        for period in [0.0, -0.0, -20_000.0, f32::NAN, f32::INFINITY] {
            match pulse_to_duty(1500.0, period, DUTY_BITS) {
                Err(DutyError::InvalidPeriod { period_us }) => {
                    assert!(period_us.to_bits() == period.to_bits());
                }
                other => panic!("period {period}: {other:?}"),
            }
        }
    }

    #[test]
    fn rejects_bad_resolutions() {
        for duty_bits in [0, 16, 20, u8::MAX] {
            assert_eq!(
                pulse_to_duty(1500.0, SERVO_PERIOD_US, duty_bits),
                Err(DutyError::UnsupportedResolution { duty_bits })
            );
        }
        // resolution is checked before anything else
        assert_eq!(
            pulse_to_duty(f32::NAN, f32::NAN, 0),
            Err(DutyError::UnsupportedResolution { duty_bits: 0 })
        );
    }

    #[test]
    fn errors_display_and_are_errors() {
        fn is_error<E: core::error::Error>(_: &E) {}
        is_error(&DutyError::NonFinitePulse);

        assert_eq!(
            DutyError::NonFinitePulse.to_string(),
            "servo pulse width is not a finite number"
        );
        assert_eq!(
            DutyError::InvalidPeriod { period_us: -1.0 }.to_string(),
            "PWM period -1 us is not a positive finite number"
        );
        assert_eq!(
            DutyError::PulseOutOfRange {
                pulse_us: 25_000.0,
                period_us: 20_000.0
            }
            .to_string(),
            "servo pulse 25000 us is outside the PWM period 0..=20000 us"
        );
        assert_eq!(
            DutyError::UnsupportedResolution { duty_bits: 16 }.to_string(),
            "duty resolution of 16 bits is outside 1..=15"
        );
    }

    #[test]
    fn servo_output_checks_once() {
        let out = ServoOutput::default();
        assert_eq!(out, ServoOutput::DEFAULT);
        assert_eq!(out.period_us(), SERVO_PERIOD_US);
        assert_eq!(out.duty_bits(), DUTY_BITS);
        assert_eq!(out.full_scale(), 16384);
        assert_eq!(out.step_us(), duty_step_us(SERVO_PERIOD_US, DUTY_BITS));
        assert_eq!(out.duty(HOME_PULSE_US), Ok(1229));
        assert_eq!(out.duty(f32::NAN), Err(DutyError::NonFinitePulse));

        assert_eq!(ServoOutput::new(SERVO_PERIOD_US, DUTY_BITS), Ok(out));
        assert_eq!(
            ServoOutput::new(SERVO_PERIOD_US, 0),
            Err(DutyError::UnsupportedResolution { duty_bits: 0 })
        );
        assert_eq!(
            ServoOutput::new(0.0, DUTY_BITS),
            Err(DutyError::InvalidPeriod { period_us: 0.0 })
        );
        assert_eq!(
            ServoOutput::new(3000.0, MAX_DUTY_BITS).map(|o| o.full_scale()),
            Ok(32768)
        );
    }

    #[test]
    fn pwm_constants_agree() {
        assert_eq!(1_000_000.0 / PWM_FREQUENCY_HZ as f32, SERVO_PERIOD_US);
    }

    #[test]
    fn joints_are_in_chain_order() {
        for (i, joint) in Joint::ALL.iter().enumerate() {
            assert_eq!(joint.index(), i);
            assert!(!joint.name().is_empty());
        }
        for table in [PINS, PINS_ESP32C3, PINS_ESP32] {
            for (pin, joint) in table.iter().zip(Joint::ALL) {
                assert_eq!(pin.joint, joint);
            }
        }
        assert_eq!(gpio_for(Joint::Base), PINS[0].gpio);
        assert_eq!(gpio_for(Joint::Gripper), PINS[5].gpio);
    }

    fn assert_distinct(table: &[ServoPin; 6]) {
        for (i, a) in table.iter().enumerate() {
            for b in &table[i + 1..] {
                assert_ne!(
                    a.gpio, b.gpio,
                    "{:?} and {:?} share a GPIO",
                    a.joint, b.joint
                );
            }
        }
    }

    #[test]
    fn esp32c3_pins_avoid_reserved_pads() {
        assert_distinct(&PINS_ESP32C3);
        for pin in PINS_ESP32C3 {
            let reserved = matches!(pin.gpio, 0..=2 | 8 | 9 | 11..=21);
            assert!(!reserved, "{:?} on reserved GPIO{}", pin.joint, pin.gpio);
            assert!(pin.gpio <= 21, "the C3 has GPIO0..=21");
        }
    }

    #[test]
    fn esp32_pins_avoid_reserved_pads() {
        assert_distinct(&PINS_ESP32);
        for pin in PINS_ESP32 {
            let reserved = matches!(pin.gpio, 0..=3 | 5..=12 | 14 | 15 | 34..);
            assert!(!reserved, "{:?} on reserved GPIO{}", pin.joint, pin.gpio);
            assert!(!matches!(pin.gpio, 20 | 24 | 28..=31), "no such pad");
        }
    }

    #[test]
    fn default_build_uses_the_c3_table() {
        #[cfg(not(all(feature = "esp32", not(feature = "esp32c3"))))]
        assert_eq!(PINS, PINS_ESP32C3);
        #[cfg(all(feature = "esp32", not(feature = "esp32c3")))]
        assert_eq!(PINS, PINS_ESP32);
    }
}
