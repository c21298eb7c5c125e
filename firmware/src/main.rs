//! reachlab's firmware image for the ESP32-C3 (and, with
//! `--no-default-features --features esp32`, the classic ESP32).
//!
//! Only wiring lives here; the logic is [`firmware::Controller`], tested on the host. On boot:
//!
//! 1. one LEDC low-speed timer at 50 Hz with 14-bit duty, six LEDC channels on the GPIOs of
//!    [`firmware::PINS`], all held low (no pulses: servos limp until the soft start attaches
//!    them one by one);
//! 2. the stored configuration from the start of the flash's `nvs` data partition (factory
//!    defaults when there is none; the record format is in `firmware::storage`) and the stored
//!    program from its second sector (`firmware::storage::PROGRAM_OFFSET`; the partition must be
//!    at least 8 KiB, espflash's default is 24 KiB). A stored program never runs at power-up;
//!    there is no autostart;
//! 3. the serial links: on the C3 both the built-in USB-Serial-JTAG (the C3's USB port) and
//!    UART0 at 115200 8N1 (GPIO20 RX, GPIO21 TX: the USB-UART bridge of boards like the
//!    DevKitM-1), so one image suits every C3 board; the first port to send a valid line or frame
//!    holds the session (`firmware::ports`). The classic ESP32 uses UART0 (its board's bridge);
//! 4. the BOOT button (GPIO9 on the C3, GPIO0 on the classic ESP32; low when pressed, with the
//!    internal pull-up), read every tick through `firmware::button` (30 ms debounce): a press runs
//!    the stored program, or stops it if it runs (`Controller::button_pressed`);
//! 5. a loop: bytes from each port go through `firmware::ports` into the controller as they
//!    arrive; every 20 ms it ticks and the six pulse widths go to LEDC; pending replies go out to
//!    the holding port as it takes them, never blocking.
//!
//! Build and flash with `cargo fw-run` (see `.cargo/config.toml`). On any other target (the
//! host, wasm) this binary is an empty stub so that workspace-wide `cargo clippy --all-targets`
//! and `cargo test` stay hardware-free.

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

/// The serial link and the flash record, behind the two small interfaces the loop needs.
#[cfg(target_os = "none")]
mod board {
    use esp_bootloader_esp_idf::partitions::{
        DataPartitionSubType, PARTITION_TABLE_MAX_LEN, PartitionType, read_partition_table,
    };
    use esp_hal::Blocking;
    use esp_storage::FlashStorage;
    use firmware::ik_core::program::stored::MAX_PROGRAM_RECORD;
    use firmware::storage::{MAX_RECORD, PROGRAM_OFFSET, Storage, StorageError};

    /// A byte link that never blocks.
    pub trait Link {
        /// Reads what has arrived into `buf`; returns how many bytes.
        fn read_some(&mut self, buf: &mut [u8]) -> usize;
        /// Writes as much of `data` as the link takes now; returns how many bytes.
        fn write_some(&mut self, data: &[u8]) -> usize;
    }

    impl Link for esp_hal::uart::Uart<'_, Blocking> {
        fn read_some(&mut self, buf: &mut [u8]) -> usize {
            if self.read_ready() {
                // An overrun or framing error loses bytes; the frame CRC catches the damage.
                self.read(buf).unwrap_or(0)
            } else {
                0
            }
        }

        fn write_some(&mut self, data: &[u8]) -> usize {
            if data.is_empty() || !self.write_ready() {
                return 0;
            }
            self.write(data).unwrap_or(0)
        }
    }

    #[cfg(feature = "esp32c3")]
    impl Link for esp_hal::usb::usb_serial_jtag::UsbSerialJtag<'_, Blocking> {
        fn read_some(&mut self, buf: &mut [u8]) -> usize {
            let mut n = 0;
            while n < buf.len() {
                match self.read_byte() {
                    Ok(b) => {
                        buf[n] = b;
                        n += 1;
                    }
                    Err(_) => break,
                }
            }
            n
        }

        fn write_some(&mut self, data: &[u8]) -> usize {
            let mut n = 0;
            for &b in data {
                if self.write_byte_nb(b).is_err() {
                    break;
                }
                n += 1;
            }
            if n > 0 {
                // Hand the USB FIFO to the host now rather than when 64 bytes have piled up;
                // with no host attached this just reports "would block".
                let _ = self.flush_tx_nb();
            }
            n
        }
    }

    /// The configuration record at the start of the `nvs` data partition (the ESP-IDF NVS
    /// library is not used, so the partition is free; espflash's default table has one), and the
    /// program record [`PROGRAM_OFFSET`] into it, a sector of its own.
    pub struct FlashRecord<'d> {
        flash: FlashStorage<'d>,
        offset: Option<u32>,
        /// Where the program record is; `None` when the partition is too small for it.
        program: Option<u32>,
    }

    impl<'d> FlashRecord<'d> {
        /// Finds the partition; without one, loads fail (factory defaults) and stores are refused.
        pub fn new(flash: esp_hal::peripherals::FLASH<'d>) -> Self {
            let mut flash = FlashStorage::new(flash);
            let mut table = [0u8; PARTITION_TABLE_MAX_LEN];
            let nvs = read_partition_table(&mut flash, &mut table)
                .ok()
                .and_then(|t| {
                    t.find_partition(PartitionType::Data(DataPartitionSubType::Nvs))
                        .ok()
                        .flatten()
                })
                .map(|p| (p.offset(), p.len() as usize));
            let offset = nvs.filter(|&(_, len)| len >= MAX_RECORD).map(|(at, _)| at);
            let program = nvs
                .filter(|&(_, len)| len >= PROGRAM_OFFSET as usize + MAX_PROGRAM_RECORD)
                .map(|(at, _)| at + PROGRAM_OFFSET);
            Self {
                flash,
                offset,
                program,
            }
        }

        fn read_at(
            &mut self,
            offset: Option<u32>,
            buf: &mut [u8],
            max: usize,
        ) -> Result<usize, StorageError> {
            let offset = offset.ok_or(StorageError::Io)?;
            let n = buf.len().min(max);
            self.flash
                .read(offset, &mut buf[..n])
                .map_err(|_| StorageError::Io)?;
            Ok(n)
        }

        fn write_at(
            &mut self,
            offset: Option<u32>,
            record: &[u8],
            max: usize,
        ) -> Result<(), StorageError> {
            let offset = offset.ok_or(StorageError::Io)?;
            if record.len() > max {
                return Err(StorageError::TooLarge);
            }
            // Read-modify-write of the 4 KiB sector, erased first (esp-storage does it).
            self.flash
                .write(offset, record)
                .map_err(|_| StorageError::Io)
        }
    }

    impl Storage for FlashRecord<'_> {
        fn load(&mut self, buf: &mut [u8]) -> Result<usize, StorageError> {
            self.read_at(self.offset, buf, MAX_RECORD)
        }

        fn store(&mut self, record: &[u8]) -> Result<(), StorageError> {
            self.write_at(self.offset, record, MAX_RECORD)
        }

        fn load_program(&mut self, buf: &mut [u8]) -> Result<usize, StorageError> {
            self.read_at(self.program, buf, MAX_PROGRAM_RECORD)
        }

        fn store_program(&mut self, record: &[u8]) -> Result<(), StorageError> {
            self.write_at(self.program, record, MAX_PROGRAM_RECORD)
        }
    }
}

#[cfg(target_os = "none")]
#[esp_hal::main]
fn main() -> ! {
    use board::Link;
    use esp_hal::{
        gpio::{AnyPin, DriveMode, Input, InputConfig, Pull},
        ledc::{
            LSGlobalClkSource, Ledc, LowSpeed,
            channel::{self, ChannelHW, ChannelIFace},
            timer::{self, TimerIFace},
        },
        time::{Duration, Instant, Rate},
    };
    use firmware::button::Button;
    use firmware::controller::TICK_MS;
    use firmware::ik_core::proto::{Build, Chip};
    use firmware::ports::Feed;
    use firmware::{Controller, DUTY_BITS, Options, PINS, PWM_FREQUENCY_HZ, ServoOutput};

    let peripherals = esp_hal::init(esp_hal::Config::default());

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

    // LEDC channel n drives the GPIO of row n of `firmware::PINS`, the one servo pin table.
    let numbers = [
        channel::Number::Channel0,
        channel::Number::Channel1,
        channel::Number::Channel2,
        channel::Number::Channel3,
        channel::Number::Channel4,
        channel::Number::Channel5,
    ];
    let mut channels = core::array::from_fn::<_, 6, _>(|row| {
        // SAFETY: one instance per pin: `PINS` names six distinct GPIOs that exist on this chip,
        // outside the serial link's and the flash's (lib.rs tests both tables), and this image
        // never takes the typed `peripherals.GPIOn` of any of them.
        let pin = unsafe { AnyPin::steal(PINS[row].gpio) };
        ledc.channel::<LowSpeed>(numbers[row], pin)
    });

    for channel in &mut channels {
        // Duty 0: the output stays low, no pulses, until the soft start attaches the servo.
        channel
            .configure(channel::config::Config {
                timer: &servo_timer,
                duty_pct: 0,
                drive_mode: DriveMode::PushPull,
            })
            .expect("LEDC channel configures");
    }

    let storage = board::FlashRecord::new(peripherals.FLASH);

    // The BOOT button: low when pressed (it shorts the pin to ground), high on the pull-up.
    #[cfg(feature = "esp32c3")]
    let boot = Input::new(
        peripherals.GPIO9,
        InputConfig::default().with_pull(Pull::Up),
    );
    #[cfg(all(feature = "esp32", not(feature = "esp32c3")))]
    let boot = Input::new(
        peripherals.GPIO0,
        InputConfig::default().with_pull(Pull::Up),
    );
    let mut button = Button::new();

    // Every port the chip listens on; `firmware::ports` decides which one holds the session.
    #[cfg(feature = "esp32c3")]
    let (mut usb, mut uart, chip) = (
        esp_hal::usb::usb_serial_jtag::UsbSerialJtag::new(peripherals.USB_DEVICE),
        esp_hal::uart::Uart::new(peripherals.UART0, esp_hal::uart::Config::default())
            .expect("UART0 takes 115200 8N1")
            .with_rx(peripherals.GPIO20)
            .with_tx(peripherals.GPIO21),
        Chip::Esp32c3,
    );
    #[cfg(feature = "esp32c3")]
    let mut links: [&mut dyn Link; 2] = [&mut usb, &mut uart];
    #[cfg(feature = "esp32c3")]
    let mut ports = firmware::ports::Ports::<2>::new();
    #[cfg(all(feature = "esp32", not(feature = "esp32c3")))]
    let (mut uart, chip) = (
        esp_hal::uart::Uart::new(peripherals.UART0, esp_hal::uart::Config::default())
            .expect("UART0 takes 115200 8N1")
            .with_rx(peripherals.GPIO3)
            .with_tx(peripherals.GPIO1),
        Chip::Esp32,
    );
    #[cfg(all(feature = "esp32", not(feature = "esp32c3")))]
    let mut links: [&mut dyn Link; 1] = [&mut uart];
    #[cfg(all(feature = "esp32", not(feature = "esp32c3")))]
    let mut ports = firmware::ports::Ports::<1>::new();

    // The build id `firmware/build.rs` worked out (git commit and dirty flag).
    const BUILD: Build = match Build::parse(env!("REACHLAB_BUILD")) {
        Some(build) => build,
        None => panic!("firmware/build.rs gave a build id Build::parse does not read"),
    };
    let mut options = Options::new(chip);
    options.build = BUILD;
    let mut controller = Controller::new(storage, options);
    let output = ServoOutput::DEFAULT;
    let period = Duration::from_millis(u64::from(TICK_MS));
    let mut next_tick = Instant::now();
    let mut rx = [0u8; 64];

    loop {
        let now_ms = Instant::now().duration_since_epoch().as_millis() as u32;
        for (port, link) in links.iter_mut().enumerate() {
            let n = link.read_some(&mut rx);
            ports.receive(port, &rx[..n], now_ms, |feed| match feed {
                Feed::Handover { .. } => controller.port_changed(),
                Feed::Bytes(bytes) => controller.receive(bytes),
            });
        }

        let now = Instant::now();
        if now >= next_tick {
            // The controller's clock: milliseconds since boot, wrapping after 49 days.
            let tick_ms = now.duration_since_epoch().as_millis() as u32;
            if button.update(boot.is_low(), tick_ms) {
                controller.button_pressed();
            }
            controller.tick(tick_ms);
            for (channel, pulse_us) in channels.iter_mut().zip(controller.pulses_us()) {
                // pulse_us / 20000 µs × 2^14 steps (1.22 µs each); 0 µs keeps the line low.
                // The controller only gives pulses in the servo's range, which always fit.
                let duty = output.duty(pulse_us).unwrap_or(0);
                channel.set_duty_hw(u32::from(duty));
            }
            next_tick += period;
            // After a stall, carry on from now instead of ticking in a burst to catch up.
            if now >= next_tick + period {
                next_tick = now + period;
            }
        }

        // Replies go to the port that holds the session; before one does (the boot hello), to
        // every port, as far as each takes them.
        let pending = controller.output();
        if !pending.is_empty() {
            let mut written = 0;
            for (port, link) in links.iter_mut().enumerate() {
                if ports.replies_to(port) {
                    written = written.max(link.write_some(pending));
                }
            }
            controller.consume_output(written);
        }
    }
}
