//! What the device says about itself, as text lines for a person (`M114`, `M115`, `M503`,
//! `help`, the power-up banner) and as frames for a host (`Hello`, `Config`), and the small
//! number formats the lines use.

use core::fmt::{self, Display};

use ik_core::Joint;
use ik_core::math::to_deg;
use ik_core::proto::{self, Chip, DeviceConfig, DeviceMessage, WatchdogAction, text};

use super::reply::Outbox;
use super::{Controller, FIRMWARE_VERSION, TICK_HZ};
use crate::storage::Storage;

/// A report a command asks for; each front end renders it its own way.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Report {
    /// Who this is: a `Hello` frame, or the `M115` line.
    About,
    /// Where the arm is (`M114`); the status frames carry it for a host.
    Position,
    /// The configuration: one `Config` frame per item, or `M503`'s `M250`/`M251` lines.
    Config,
    /// The text commands (`help`).
    Help,
    /// The stored program (`M803`, and after a store): a `Program` frame, or one line.
    Program,
}

/// The power-up line.
pub(super) fn banner(out: &mut Outbox, chip: Chip, factory_defaults: bool) {
    out.line_fmt(format_args!(
        "reachlab firmware {} protocol {} on {}: soft start{}; type help",
        Version(FIRMWARE_VERSION),
        proto::VERSION,
        chip.name(),
        if factory_defaults {
            ", factory config"
        } else {
            ""
        }
    ));
}

impl<S: Storage> Controller<S> {
    /// A report as text lines (the `ok` follows).
    pub(super) fn report_lines(&mut self, report: Report) {
        match report {
            Report::About => self.out.line_fmt(format_args!(
                "FIRMWARE_NAME:reachlab FIRMWARE_VERSION:{} BUILD:{} PROTOCOL_VERSION:{} CHIP:{} TICK_HZ:{}",
                Version(FIRMWARE_VERSION),
                self.options.build,
                proto::VERSION,
                self.options.chip.name(),
                TICK_HZ
            )),
            Report::Position => self.position_lines(),
            Report::Config => {
                config_lines(&mut self.out, self.machine.config());
                self.out.line(if self.machine.unstored() {
                    b"; not stored: M500 stores it, M501 goes back to the stored one"
                } else if self.machine.factory_defaults() {
                    b"; factory configuration, nothing stored"
                } else {
                    b"; stored"
                });
            }
            Report::Help => {
                for line in text::HELP {
                    self.out.line(line.as_bytes());
                }
            }
            Report::Program => self.program_lines(),
        }
    }

    /// A report as frames (the ack follows, where the request had a `seq`).
    pub(super) fn report_frames(&mut self, report: Report) {
        match report {
            Report::About => {
                let hello = DeviceMessage::Hello(self.info());
                self.out.frame(&hello);
            }
            Report::Config => {
                for item in self.machine.config().items() {
                    self.out.frame(&DeviceMessage::Config(item));
                }
            }
            Report::Program => {
                let info = self.machine.programs().info();
                self.out.frame(&DeviceMessage::Program(info));
            }
            // No frame asks for these: a host reads the position from the status frames.
            Report::Position | Report::Help => {}
        }
    }

    /// `M803`: the stored program (name, waypoints, CRC as `M802 C` takes it, running), and an
    /// upload under way.
    fn program_lines(&mut self) {
        let programs = self.machine.programs();
        let info = programs.info();
        match programs.stored() {
            Some(program) => self.out.line_fmt(format_args!(
                "program:\"{}\" waypoints:{} crc:{:08x} {}",
                program.name.as_str(),
                info.waypoints,
                info.crc,
                if info.running { "running" } else { "stored" },
            )),
            None => match programs.load_error() {
                Some(why) => self.out.line_fmt(format_args!("program: none ({why})")),
                None => self.out.line(b"program: none stored"),
            },
        }
        if info.running {
            self.out
                .line_fmt(format_args!("; at waypoint {}", u16::from(info.waypoint)));
        }
        if let Some((received, count)) = programs.upload_progress() {
            self.out.line_fmt(format_args!(
                "; upload: {received} of {count} waypoints received (M801 I{received} next, then M802)"
            ));
        }
    }

    /// `M114`: tip (cm) and tool pitch (deg), joints (deg) and state; pulses (µs) and health.
    fn position_lines(&mut self) {
        let flags = self.flags().0;
        let machine = &self.machine;
        let pose = machine.pose();
        let tip = machine.arm().tip(&pose.joints);
        let pitch = to_deg(machine.arm().tool_pitch(&pose.joints));
        let degrees = pose.to_degrees();
        self.out.line_fmt(format_args!(
            "X:{} Y:{} Z:{} P:{} B:{} S:{} E:{} W:{} R:{} G:{} state:{}",
            Num(tip[0]),
            Num(tip[1]),
            Num(tip[2]),
            Num(pitch),
            Num(degrees[0]),
            Num(degrees[1]),
            Num(degrees[2]),
            Num(degrees[3]),
            Num(degrees[4]),
            Num(degrees[5]),
            machine.state().name()
        ));
        let pulses = machine.rounded_pulses_us();
        self.out.line_fmt(format_args!(
            "pulses_us:{} {} {} {} {} {} flags:{:#04x} rx_errors:{}",
            pulses[0], pulses[1], pulses[2], pulses[3], pulses[4], pulses[5], flags, self.rx_errors
        ));
    }
}

/// `M503`: the configuration as the `M250`/`M251` lines that restore it, and the geometry.
fn config_lines(out: &mut Outbox, config: &DeviceConfig) {
    for (joint, settings) in Joint::ALL.iter().zip(&config.joints) {
        out.line_fmt(format_args!(
            "M250 J{} L{} U{} H{} P{} Z{} K{} D{} A{} B{} V{} ; {}",
            joint.index(),
            Centi(settings.min_cdeg.into()),
            Centi(settings.max_cdeg.into()),
            Centi(settings.home_cdeg.into()),
            Centi(settings.park_cdeg.into()),
            settings.pulse_at_zero_us,
            Milli(settings.us_per_deg_milli),
            u8::from(settings.reversed),
            settings.min_us,
            settings.max_us,
            settings.max_speed_dps,
            joint.name()
        ));
    }
    let watchdog = config.watchdog;
    out.line_fmt(format_args!(
        "M251 T{} D{} ; watchdog",
        watchdog.timeout_ms,
        u8::from(watchdog.action == WatchdogAction::Detach)
    ));
    let geometry = config.geometry;
    out.line_fmt(format_args!(
        "; geometry d0:{} L1:{} L2:{} L3:{} cm",
        Centi(geometry.base_height.into()),
        Centi(geometry.l1.into()),
        Centi(geometry.l2.into()),
        Centi(geometry.l3.into())
    ));
    let sag = config.sag;
    if sag.compliance_cdeg_per_nm != [0; 3] {
        let c = sag.compliance_cdeg_per_nm;
        let m = sag.masses_g;
        out.line_fmt(format_args!(
            "; sag shoulder:{} elbow:{} wrist:{} deg/N*m masses g:{} {} {} {} {} {} (compensated in the pulses)",
            Centi(c[0].into()),
            Centi(c[1].into()),
            Centi(c[2].into()),
            m[0],
            m[1],
            m[2],
            m[3],
            m[4],
            m[5]
        ));
    } else {
        out.line(b"; sag none (a rigid arm)");
    }
}

/// A version as "major.minor.patch".
struct Version([u8; 3]);

impl Display for Version {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [major, minor, patch] = self.0;
        write!(f, "{major}.{minor}.{patch}")
    }
}

/// Centi-units shown as a decimal ("-90.00").
pub(super) struct Centi(pub(super) i32);

impl Display for Centi {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let value = self.0;
        let sign = if value < 0 { "-" } else { "" };
        write!(
            f,
            "{sign}{}.{:02}",
            value.unsigned_abs() / 100,
            value.unsigned_abs() % 100
        )
    }
}

/// A value to two decimals, with no "-0.00" for a value that rounds to zero.
struct Num(f32);

impl Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let value = if self.0.abs() < 0.005 { 0.0 } else { self.0 };
        write!(f, "{value:.2}")
    }
}

/// Milli-units shown as a decimal ("11.111").
struct Milli(u16);

impl Display for Milli {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{:03}", self.0 / 1000, self.0 % 1000)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::string::ToString;

    #[test]
    fn number_formats() {
        assert_eq!(Centi(-9000).to_string(), "-90.00");
        assert_eq!(Centi(-5).to_string(), "-0.05");
        assert_eq!(Centi(18000).to_string(), "180.00");
        assert_eq!(Centi(i32::from(i16::MIN)).to_string(), "-327.68");
        assert_eq!(Num(-0.004).to_string(), "0.00");
        assert_eq!(Num(-0.006).to_string(), "-0.01");
        assert_eq!(Num(47.5).to_string(), "47.50");
        assert_eq!(Milli(11_111).to_string(), "11.111");
        assert_eq!(Milli(5).to_string(), "0.005");
        assert_eq!(Version([0, 1, 12]).to_string(), "0.1.12");
    }
}
