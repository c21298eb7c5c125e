//! reachlab's firmware image for the ESP32-C3 (and, with
//! `--no-default-features --features esp32`, the classic ESP32).
//!
//! On boot it sets up one LEDC low-speed timer at 50 Hz with 14-bit duty,
//! connects six LEDC channels to the GPIOs in [`firmware::PINS`], parks every
//! servo at the 1500 µs home pulse and then idles, printing a heartbeat.
//!
//! Build and flash with `cargo fw-run` (see `.cargo/config.toml`). On any
//! other target (the host, wasm) this binary is an empty stub so that
//! workspace-wide `cargo clippy --all-targets` and `cargo test` stay
//! hardware-free.

#![cfg_attr(target_os = "none", no_std, no_main)]

/// Host stub: the real entry point only exists on the bare-metal target.
#[cfg(not(target_os = "none"))]
fn main() {}

#[cfg(all(target_os = "none", feature = "esp32c3", feature = "esp32"))]
compile_error!(
    "features `esp32c3` and `esp32` are exclusive: use `--no-default-features --features esp32` for the classic ESP32"
);

#[cfg(all(target_os = "none", not(any(feature = "esp32c3", feature = "esp32"))))]
compile_error!("select a chip with feature `esp32c3` (the default) or `esp32`");

// Panic handler that prints a backtrace over esp-println.
#[cfg(target_os = "none")]
use esp_backtrace as _;

// The application descriptor the ESP-IDF second-stage bootloader (and
// espflash) check; lands in the `.flash.appdesc` section.
#[cfg(target_os = "none")]
esp_bootloader_esp_idf::esp_app_desc!();

#[cfg(target_os = "none")]
#[esp_hal::main]
fn main() -> ! {
    use esp_hal::{
        gpio::{AnyPin, DriveMode, Pin},
        ledc::{
            LSGlobalClkSource, Ledc, LowSpeed,
            channel::{self, ChannelHW, ChannelIFace},
            timer::{self, TimerIFace},
        },
        time::{Duration, Instant, Rate},
    };
    use esp_println::println;
    use firmware::{
        DUTY_BITS, HOME_PULSE_US, PINS, PWM_FREQUENCY_HZ, SERVO_PERIOD_US, pulse_to_duty,
    };

    let peripherals = esp_hal::init(esp_hal::Config::default());

    println!(
        "reachlab firmware {} says hello: {} Hz servo PWM, {}-bit duty",
        env!("CARGO_PKG_VERSION"),
        PWM_FREQUENCY_HZ,
        DUTY_BITS
    );

    // The typed GPIO singletons for each entry of `PINS`, in the same order;
    // the loop below asserts that the numbers agree.
    #[cfg(feature = "esp32c3")]
    let servo_pins: [AnyPin<'static>; 6] = [
        peripherals.GPIO3.degrade(),
        peripherals.GPIO4.degrade(),
        peripherals.GPIO5.degrade(),
        peripherals.GPIO6.degrade(),
        peripherals.GPIO7.degrade(),
        peripherals.GPIO10.degrade(),
    ];
    #[cfg(all(feature = "esp32", not(feature = "esp32c3")))]
    let servo_pins: [AnyPin<'static>; 6] = [
        peripherals.GPIO13.degrade(),
        peripherals.GPIO25.degrade(),
        peripherals.GPIO26.degrade(),
        peripherals.GPIO27.degrade(),
        peripherals.GPIO32.degrade(),
        peripherals.GPIO33.degrade(),
    ];

    let mut ledc = Ledc::new(peripherals.LEDC);
    ledc.set_global_slow_clock(LSGlobalClkSource::APBClk);

    // 80 MHz APB / (50 Hz * 2^14) gives a divider of 97.66, well inside the
    // hardware's range.
    let mut servo_timer = ledc.timer::<LowSpeed>(timer::Number::Timer0);
    servo_timer
        .configure(timer::config::Config {
            duty: timer::config::Duty::try_from(u32::from(DUTY_BITS))
                .expect("LEDC supports DUTY_BITS"),
            clock_source: timer::LSClockSource::APBClk,
            frequency: Rate::from_hz(PWM_FREQUENCY_HZ),
        })
        .expect("LEDC timer accepts 50 Hz at 14 bits");

    let home = pulse_to_duty(HOME_PULSE_US, SERVO_PERIOD_US, DUTY_BITS)
        .expect("the home pulse fits in the servo period");

    let [pin0, pin1, pin2, pin3, pin4, pin5] = servo_pins;
    let mut channels = [
        (channel::Number::Channel0, pin0),
        (channel::Number::Channel1, pin1),
        (channel::Number::Channel2, pin2),
        (channel::Number::Channel3, pin3),
        (channel::Number::Channel4, pin4),
        (channel::Number::Channel5, pin5),
    ]
    .map(|(number, pin)| {
        let gpio = pin.number();
        (gpio, ledc.channel::<LowSpeed>(number, pin))
    });

    for (servo, (gpio, channel)) in PINS.iter().zip(channels.iter_mut()) {
        assert_eq!(
            *gpio, servo.gpio,
            "servo_pins out of step with firmware::PINS"
        );
        channel
            .configure(channel::config::Config {
                timer: &servo_timer,
                duty_pct: 0,
                drive_mode: DriveMode::PushPull,
            })
            .expect("LEDC channel configures");
        // Straight to the exact duty value: `duty_pct` only has 1 % steps.
        channel.set_duty_hw(u32::from(home));
        println!(
            "  {:<11} GPIO{:<2} -> {} us home (duty {}/{})",
            servo.joint.name(),
            servo.gpio,
            HOME_PULSE_US as u32,
            home,
            1u32 << DUTY_BITS
        );
    }

    println!("all six servos at home; idling");

    let mut beats: u32 = 0;
    loop {
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(10) {}
        beats = beats.wrapping_add(1);
        println!("heartbeat {beats}: holding home pose");
    }
}
