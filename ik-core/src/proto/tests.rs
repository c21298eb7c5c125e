//! Pinned bytes, round trips, sizes and the decoder's stream handling.

use std::vec;
use std::vec::Vec;

use proptest::prelude::*;
use std::string::ToString;

use super::*;
use crate::program::stored::{ProgramInfo, ProgramName, StoredGoal, StoredLimits, StoredWaypoint};

fn frame<M: serde::Serialize>(m: &M) -> Vec<u8> {
    let mut buf = [0u8; MAX_FRAME];
    let n = encode(m, &mut buf).unwrap();
    buf[..n].to_vec()
}

fn paper_joint() -> JointConfig {
    DeviceConfig::paper().joints[1]
}

/// One of every message, with the frame each must encode to. Changing the wire format breaks
/// this table; that is the point. (The first entry is worked by hand in `heartbeat_by_hand`.)
fn pinned() -> Vec<(Vec<u8>, &'static [u8])> {
    let paper = DeviceConfig::paper();
    let host = |m: HostMessage| frame(&m);
    let device = |m: DeviceMessage| frame(&m);
    std::vec![
        (
            host(HostMessage::Hello { version: 3 }),
            &[0x00, 0x02, 0x03, 0x06, 0x03, 0xF1, 0x36, 0x0E, 0x64, 0x00],
        ),
        (
            host(HostMessage::SetJoints {
                seq: 1,
                joints: [0, 9000, -4500, 0, 0, 9000],
                duration_ms: None
            }),
            &[
                0x00, 0x04, 0x03, 0x01, 0x01, 0x06, 0xD0, 0x8C, 0x01, 0xA7, 0x46, 0x01, 0x04, 0xD0,
                0x8C, 0x01, 0x05, 0xF0, 0x80, 0x19, 0x32, 0x00
            ],
        ),
        (
            host(HostMessage::SetJoints {
                seq: 300,
                joints: [-9000, 18000, 9000, -9000, 9000, 0],
                duration_ms: Some(1500)
            }),
            &[
                0x00, 0x14, 0x03, 0x01, 0xAC, 0x02, 0xCF, 0x8C, 0x01, 0xA0, 0x99, 0x02, 0xD0, 0x8C,
                0x01, 0xCF, 0x8C, 0x01, 0xD0, 0x8C, 0x01, 0x08, 0x01, 0xDC, 0x0B, 0x96, 0xE8, 0xCA,
                0xB0, 0x00
            ],
        ),
        (
            host(HostMessage::MoveTo {
                seq: 2,
                x: 1000,
                y: 0,
                z: 3000,
                pitch: Pitch::Auto,
                duration_ms: None
            }),
            &[
                0x00, 0x06, 0x03, 0x02, 0x02, 0xD0, 0x0F, 0x03, 0xF0, 0x2E, 0x01, 0x05, 0x53, 0x30,
                0x4E, 0x8A, 0x00
            ],
        ),
        (
            host(HostMessage::MoveTo {
                seq: 3,
                x: 2000,
                y: -500,
                z: 500,
                pitch: Pitch::Fixed(-9000),
                duration_ms: Some(800)
            }),
            &[
                0x00, 0x15, 0x03, 0x02, 0x03, 0xA0, 0x1F, 0xE7, 0x07, 0xE8, 0x07, 0x01, 0xCF, 0x8C,
                0x01, 0x01, 0xA0, 0x06, 0xFD, 0x1E, 0x30, 0xD7, 0x00
            ],
        ),
        (
            host(HostMessage::Home { seq: 4 }),
            &[0x00, 0x08, 0x03, 0x03, 0x04, 0x91, 0xF0, 0x47, 0xD1, 0x00],
        ),
        (
            host(HostMessage::Stop { seq: 5 }),
            &[0x00, 0x08, 0x03, 0x04, 0x05, 0xC0, 0x56, 0x01, 0xE9, 0x00],
        ),
        (
            host(HostMessage::SetConfig {
                seq: 6,
                item: ConfigItem::Joint {
                    joint: 1,
                    config: paper_joint()
                }
            }),
            &[
                0x00, 0x04, 0x03, 0x05, 0x06, 0x02, 0x01, 0x0E, 0xA0, 0x99, 0x02, 0xD0, 0x8C, 0x01,
                0xD0, 0x8C, 0x01, 0xE8, 0x07, 0xE7, 0x56, 0x0A, 0xF4, 0x03, 0xC4, 0x13, 0x5A, 0xE7,
                0x12, 0xBB, 0x03, 0x00
            ],
        ),
        (
            host(HostMessage::SetConfig {
                seq: 7,
                item: ConfigItem::Geometry(paper.geometry)
            }),
            &[
                0x00, 0x11, 0x03, 0x05, 0x07, 0x01, 0xCC, 0x08, 0xB0, 0x09, 0xB0, 0x09, 0xE2, 0x09,
                0x23, 0x86, 0xB0, 0x86, 0x00
            ],
        ),
        (
            host(HostMessage::SetConfig {
                seq: 8,
                item: ConfigItem::Watchdog(WatchdogConfig {
                    timeout_ms: 500,
                    action: WatchdogAction::Detach
                })
            }),
            &[
                0x00, 0x0C, 0x03, 0x05, 0x08, 0x02, 0xF4, 0x03, 0x01, 0x43, 0x6F, 0xD7, 0x88, 0x00
            ],
        ),
        (
            host(HostMessage::Heartbeat { seq: 7 }),
            &[0x00, 0x08, 0x03, 0x06, 0x07, 0x6E, 0x55, 0x39, 0x35, 0x00],
        ),
        (
            host(HostMessage::GetConfig { seq: 9 }),
            &[0x00, 0x08, 0x03, 0x07, 0x09, 0x28, 0x49, 0x9A, 0xCB, 0x00],
        ),
        (
            host(HostMessage::Attach { seq: 10 }),
            &[0x00, 0x08, 0x03, 0x08, 0x0A, 0x5D, 0x04, 0x0B, 0xD5, 0x00],
        ),
        (
            host(HostMessage::Detach { seq: 11 }),
            &[0x00, 0x08, 0x03, 0x09, 0x0B, 0x8A, 0x05, 0x17, 0xBB, 0x00],
        ),
        (
            host(HostMessage::FactoryReset { seq: 12 }),
            &[0x00, 0x08, 0x03, 0x0A, 0x0C, 0xEA, 0xC3, 0x5E, 0x0E, 0x00],
        ),
        (
            host(HostMessage::StoreConfig { seq: 13 }),
            &[0x00, 0x08, 0x03, 0x0B, 0x0D, 0x3D, 0xC2, 0x42, 0x60, 0x00],
        ),
        (
            host(HostMessage::LoadConfig { seq: 14 }),
            &[0x00, 0x08, 0x03, 0x0C, 0x0E, 0x40, 0x05, 0x0A, 0xB6, 0x00],
        ),
        // The program messages, appended after LoadConfig: the tags above never moved.
        (
            host(HostMessage::StoreProgram {
                seq: 17,
                crc: 0x1a2b_3c4d
            }),
            &[
                0x00, 0x0D, 0x03, 0x0F, 0x11, 0xCD, 0xF8, 0xAC, 0xD1, 0x01, 0xB3, 0x0B, 0x7E, 0xB8,
                0x00
            ],
        ),
        (
            host(HostMessage::RunProgram { seq: 15 }),
            &[0x00, 0x08, 0x03, 0x10, 0x0F, 0x8B, 0x68, 0x7A, 0x27, 0x00],
        ),
        (
            host(HostMessage::GetProgram { seq: 16 }),
            &[0x00, 0x08, 0x03, 0x11, 0x10, 0x3F, 0x54, 0x69, 0xB3, 0x00],
        ),
        // The sag item, appended after Watchdog: tag 3 of ConfigItem.
        (
            host(HostMessage::SetConfig {
                seq: 18,
                item: ConfigItem::Sag(SagConfig {
                    compliance_cdeg_per_nm: [400, -125, 300],
                    masses_g: [40, 30, 60, 55, 55, 200],
                }),
            }),
            &[
                0x00, 0x16, 0x03, 0x05, 0x12, 0x03, 0xA0, 0x06, 0xF9, 0x01, 0xD8, 0x04, 0x28, 0x1E,
                0x3C, 0x37, 0x37, 0xC8, 0x01, 0x6E, 0x77, 0xFA, 0x23, 0x00,
            ],
        ),
        (
            device(DeviceMessage::Nack {
                seq: 4,
                reason: Reason::ProgramRunning
            }),
            &[
                0x00, 0x09, 0x03, 0x02, 0x04, 0x0B, 0x10, 0xB8, 0xCB, 0xC3, 0x00
            ],
        ),
        (
            device(DeviceMessage::Hello(DeviceInfo {
                protocol: 2,
                firmware: [0, 1, 0],
                chip: Chip::Esp32c3,
                geometry: paper.geometry,
                tick_hz: 50,
                build: Build {
                    commit: 0x3b68_752a,
                    dirty: true
                }
            })),
            &[
                0x00, 0x02, 0x03, 0x02, 0x02, 0x02, 0x01, 0x01, 0x14, 0xCC, 0x08, 0xB0, 0x09, 0xB0,
                0x09, 0xE2, 0x09, 0x32, 0xAA, 0xEA, 0xA1, 0xDB, 0x03, 0x01, 0x16, 0x6B, 0x88, 0x19,
                0x00
            ],
        ),
        (
            device(DeviceMessage::Ack { seq: 1 }),
            &[0x00, 0x08, 0x03, 0x01, 0x01, 0x9C, 0x66, 0x1B, 0x93, 0x00],
        ),
        (
            device(DeviceMessage::Nack {
                seq: 2,
                reason: Reason::JointLimit { joint: 1 }
            }),
            &[
                0x00, 0x04, 0x03, 0x02, 0x02, 0x06, 0x01, 0xBE, 0xA1, 0x08, 0x5F, 0x00
            ],
        ),
        (
            device(DeviceMessage::Nack {
                seq: 3,
                reason: Reason::OutOfReach
            }),
            &[
                0x00, 0x09, 0x03, 0x02, 0x03, 0x01, 0xC9, 0xC7, 0x5F, 0x6C, 0x00
            ],
        ),
        (
            device(DeviceMessage::Status(Status {
                seq: 1,
                state: State::Moving,
                flags: Flags(Flags::RX_ERROR),
                joints: [0, 9000, -4500, 0, 0, 9000],
                pulses_us: [1500, 1500, 1000, 1500, 1500, 1500],
                rx_errors: 2
            })),
            &[
                0x00, 0x06, 0x03, 0x03, 0x01, 0x02, 0x08, 0x06, 0xD0, 0x8C, 0x01, 0xA7, 0x46, 0x01,
                0x15, 0xD0, 0x8C, 0x01, 0xDC, 0x0B, 0xDC, 0x0B, 0xE8, 0x07, 0xDC, 0x0B, 0xDC, 0x0B,
                0xDC, 0x0B, 0x02, 0x65, 0x20, 0x7D, 0xA3, 0x00
            ],
        ),
        (
            device(DeviceMessage::Config(ConfigItem::Watchdog(
                WatchdogConfig {
                    timeout_ms: 500,
                    action: WatchdogAction::Hold
                }
            ))),
            &[
                0x00, 0x06, 0x03, 0x04, 0x02, 0xF4, 0x03, 0x05, 0x89, 0x35, 0x3F, 0xF1, 0x00
            ],
        ),
    ]
}

#[test]
fn heartbeat_by_hand() {
    // body = version 3, variant 6 (Heartbeat), seq 7 (a one-byte varint), CRC-32 little-endian.
    let crc = crc32(&[0x03, 0x06, 0x07]);
    assert_eq!(crc, 0x3539_556E, "zlib.crc32(bytes([3, 6, 7]))");
    // body: 03 06 07 | 6E 55 39 35. COBS: each block is "distance to the next zero" then its
    // non-zero bytes; no zero here, so one block: [08] 03 06 07 6E 55 39 35 (end). Zeros around
    // the frame. (Version 1's CRC had a zero byte, which made two blocks.)
    let expect = [0x00, 0x08, 0x03, 0x06, 0x07, 0x6E, 0x55, 0x39, 0x35, 0x00];
    assert_eq!(frame(&HostMessage::Heartbeat { seq: 7 }), expect);
}

#[test]
fn every_message_pinned() {
    for (got, want) in pinned() {
        assert_eq!(got, want, "\n got {got:02X?}\nwant {want:02X?}");
    }
}

/// Named examples of every message, host's then device's.
type Examples = (
    Vec<(&'static str, HostMessage)>,
    Vec<(&'static str, DeviceMessage)>,
);

fn all_messages() -> Examples {
    let paper = DeviceConfig::paper();
    let host = std::vec![
        (
            "HostMessage::Hello { version: 2 }",
            HostMessage::Hello { version: 2 }
        ),
        (
            "HostMessage::SetJoints { seq: 1, joints: [0, 9000, -4500, 0, 0, 9000], duration_ms: None }",
            HostMessage::SetJoints {
                seq: 1,
                joints: [0, 9000, -4500, 0, 0, 9000],
                duration_ms: None
            },
        ),
        (
            "HostMessage::SetJoints { seq: 300, joints: [-9000, 18000, 9000, -9000, 9000, 0], duration_ms: Some(1500) }",
            HostMessage::SetJoints {
                seq: 300,
                joints: [-9000, 18000, 9000, -9000, 9000, 0],
                duration_ms: Some(1500),
            },
        ),
        (
            "HostMessage::MoveTo { seq: 2, x: 1000, y: 0, z: 3000, pitch: Pitch::Auto, duration_ms: None }",
            HostMessage::MoveTo {
                seq: 2,
                x: 1000,
                y: 0,
                z: 3000,
                pitch: Pitch::Auto,
                duration_ms: None
            },
        ),
        (
            "HostMessage::MoveTo { seq: 3, x: 2000, y: -500, z: 500, pitch: Pitch::Fixed(-9000), duration_ms: Some(800) }",
            HostMessage::MoveTo {
                seq: 3,
                x: 2000,
                y: -500,
                z: 500,
                pitch: Pitch::Fixed(-9000),
                duration_ms: Some(800),
            },
        ),
        ("HostMessage::Home { seq: 4 }", HostMessage::Home { seq: 4 }),
        ("HostMessage::Stop { seq: 5 }", HostMessage::Stop { seq: 5 }),
        (
            "HostMessage::SetConfig { seq: 6, item: ConfigItem::Joint { joint: 1, config: paper_joint() } }",
            HostMessage::SetConfig {
                seq: 6,
                item: ConfigItem::Joint {
                    joint: 1,
                    config: paper.joints[1]
                }
            },
        ),
        (
            "HostMessage::SetConfig { seq: 7, item: ConfigItem::Geometry(paper.geometry) }",
            HostMessage::SetConfig {
                seq: 7,
                item: ConfigItem::Geometry(paper.geometry)
            },
        ),
        (
            "HostMessage::SetConfig { seq: 8, item: ConfigItem::Watchdog(WatchdogConfig { timeout_ms: 500, action: WatchdogAction::Detach }) }",
            HostMessage::SetConfig {
                seq: 8,
                item: ConfigItem::Watchdog(WatchdogConfig {
                    timeout_ms: 500,
                    action: WatchdogAction::Detach
                }),
            },
        ),
        (
            "HostMessage::SetConfig { seq: 18, item: ConfigItem::Sag(SagConfig { compliance_cdeg_per_nm: [400, -125, 300], masses_g: [40, 30, 60, 55, 55, 200] }) }",
            HostMessage::SetConfig {
                seq: 18,
                item: ConfigItem::Sag(SagConfig {
                    compliance_cdeg_per_nm: [400, -125, 300],
                    masses_g: [40, 30, 60, 55, 55, 200],
                }),
            },
        ),
        (
            "HostMessage::Heartbeat { seq: 7 }",
            HostMessage::Heartbeat { seq: 7 }
        ),
        (
            "HostMessage::GetConfig { seq: 9 }",
            HostMessage::GetConfig { seq: 9 }
        ),
        (
            "HostMessage::Attach { seq: 10 }",
            HostMessage::Attach { seq: 10 }
        ),
        (
            "HostMessage::Detach { seq: 11 }",
            HostMessage::Detach { seq: 11 }
        ),
        (
            "HostMessage::FactoryReset { seq: 12 }",
            HostMessage::FactoryReset { seq: 12 }
        ),
        (
            "HostMessage::StoreConfig { seq: 13 }",
            HostMessage::StoreConfig { seq: 13 }
        ),
        (
            "HostMessage::LoadConfig { seq: 14 }",
            HostMessage::LoadConfig { seq: 14 }
        ),
    ];
    let device = std::vec![
        (
            "DeviceMessage::Hello(DeviceInfo { protocol: 2, firmware: [0, 1, 0], chip: Chip::Esp32c3, geometry: paper.geometry, tick_hz: 50, build: Build::UNKNOWN })",
            DeviceMessage::Hello(DeviceInfo {
                protocol: 2,
                firmware: [0, 1, 0],
                chip: Chip::Esp32c3,
                geometry: paper.geometry,
                tick_hz: 50,
                build: Build::UNKNOWN,
            }),
        ),
        (
            "DeviceMessage::Ack { seq: 1 }",
            DeviceMessage::Ack { seq: 1 }
        ),
        (
            "DeviceMessage::Nack { seq: 2, reason: Reason::JointLimit { joint: 1 } }",
            DeviceMessage::Nack {
                seq: 2,
                reason: Reason::JointLimit { joint: 1 }
            },
        ),
        (
            "DeviceMessage::Nack { seq: 3, reason: Reason::OutOfReach }",
            DeviceMessage::Nack {
                seq: 3,
                reason: Reason::OutOfReach
            },
        ),
        (
            "DeviceMessage::Status(Status { seq: 1, state: State::Moving, flags: Flags(Flags::RX_ERROR), joints: [0, 9000, -4500, 0, 0, 9000], pulses_us: [1500, 1500, 1000, 1500, 1500, 1500], rx_errors: 2 })",
            DeviceMessage::Status(Status {
                seq: 1,
                state: State::Moving,
                flags: Flags(Flags::RX_ERROR),
                joints: [0, 9000, -4500, 0, 0, 9000],
                pulses_us: [1500, 1500, 1000, 1500, 1500, 1500],
                rx_errors: 2,
            }),
        ),
        (
            "DeviceMessage::Config(ConfigItem::Watchdog(WatchdogConfig { timeout_ms: 500, action: WatchdogAction::Hold }))",
            DeviceMessage::Config(ConfigItem::Watchdog(WatchdogConfig {
                timeout_ms: 500,
                action: WatchdogAction::Hold,
            })),
        ),
    ];
    (host, device)
}

pub(super) fn arb_joint_config() -> impl Strategy<Value = JointConfig> {
    (
        (
            any::<i16>(),
            any::<i16>(),
            any::<i16>(),
            any::<i16>(),
            any::<i16>(),
        ),
        (
            any::<u16>(),
            any::<bool>(),
            any::<u16>(),
            any::<u16>(),
            any::<u16>(),
        ),
    )
        .prop_map(|((a, b, c, d, e), (f, g, h, i, j))| JointConfig {
            min_cdeg: a,
            max_cdeg: b,
            home_cdeg: c,
            park_cdeg: d,
            pulse_at_zero_us: e,
            us_per_deg_milli: f,
            reversed: g,
            min_us: h,
            max_us: i,
            max_speed_dps: j,
        })
}

pub(super) fn arb_item() -> impl Strategy<Value = ConfigItem> {
    prop_oneof![
        (any::<u8>(), arb_joint_config())
            .prop_map(|(joint, config)| ConfigItem::Joint { joint, config }),
        any::<[u16; 4]>().prop_map(|g| ConfigItem::Geometry(Geometry {
            base_height: g[0],
            l1: g[1],
            l2: g[2],
            l3: g[3]
        })),
        (any::<u16>(), any::<bool>()).prop_map(|(t, d)| ConfigItem::Watchdog(WatchdogConfig {
            timeout_ms: t,
            action: if d {
                WatchdogAction::Detach
            } else {
                WatchdogAction::Hold
            }
        })),
        (any::<[i16; 3]>(), any::<[u16; 6]>()).prop_map(|(c, m)| ConfigItem::Sag(SagConfig {
            compliance_cdeg_per_nm: c,
            masses_g: m,
        })),
    ]
}

pub(super) fn arb_host() -> impl Strategy<Value = HostMessage> {
    let pitch = prop_oneof![Just(Pitch::Auto), any::<i16>().prop_map(Pitch::Fixed)];
    prop_oneof![
        any::<u8>().prop_map(|version| HostMessage::Hello { version }),
        (any::<u16>(), any::<[i16; 6]>(), any::<Option<u16>>()).prop_map(
            |(seq, joints, duration_ms)| HostMessage::SetJoints {
                seq,
                joints,
                duration_ms
            }
        ),
        (any::<u16>(), any::<[i16; 3]>(), pitch, any::<Option<u16>>()).prop_map(
            |(seq, p, pitch, duration_ms)| HostMessage::MoveTo {
                seq,
                x: p[0],
                y: p[1],
                z: p[2],
                pitch,
                duration_ms
            }
        ),
        any::<u16>().prop_map(|seq| HostMessage::Home { seq }),
        any::<u16>().prop_map(|seq| HostMessage::Stop { seq }),
        (any::<u16>(), arb_item()).prop_map(|(seq, item)| HostMessage::SetConfig { seq, item }),
        any::<u16>().prop_map(|seq| HostMessage::Heartbeat { seq }),
        any::<u16>().prop_map(|seq| HostMessage::GetConfig { seq }),
        any::<u16>().prop_map(|seq| HostMessage::Attach { seq }),
        any::<u16>().prop_map(|seq| HostMessage::Detach { seq }),
        any::<u16>().prop_map(|seq| HostMessage::FactoryReset { seq }),
        any::<u16>().prop_map(|seq| HostMessage::StoreConfig { seq }),
        any::<u16>().prop_map(|seq| HostMessage::LoadConfig { seq }),
        (any::<u16>(), any::<u8>(), "[ -~]{0,24}", any::<[u32; 4]>()).prop_map(
            |(seq, count, name, l)| HostMessage::BeginProgram {
                seq,
                count,
                name: ProgramName::new(&name).unwrap(),
                limits: StoredLimits {
                    speed_cdeg_s: l[0],
                    accel_cdeg_s2: l[1],
                    line_speed_tenth_mm_s: l[2],
                    line_accel_tenth_mm_s2: l[3],
                },
            }
        ),
        (any::<u16>(), any::<u8>(), arb_waypoint()).prop_map(|(seq, index, waypoint)| {
            HostMessage::ProgramWaypoint {
                seq,
                index,
                waypoint,
            }
        }),
        (any::<u16>(), any::<u32>()).prop_map(|(seq, crc)| HostMessage::StoreProgram { seq, crc }),
        any::<u16>().prop_map(|seq| HostMessage::RunProgram { seq }),
        any::<u16>().prop_map(|seq| HostMessage::GetProgram { seq }),
    ]
}

pub(super) fn arb_waypoint() -> impl Strategy<Value = StoredWaypoint> {
    let goal = prop_oneof![
        (
            any::<[i16; 3]>(),
            any::<Option<i16>>(),
            any::<Option<i16>>(),
            any::<Option<i16>>()
        )
            .prop_map(|(p, pitch, wrist_roll, gripper)| StoredGoal::Tip {
                x: p[0],
                y: p[1],
                z: p[2],
                pitch,
                wrist_roll,
                gripper,
            }),
        any::<[i16; 6]>().prop_map(StoredGoal::Joints),
    ];
    (goal, any::<bool>(), any::<u32>()).prop_map(|(goal, line, dwell_ms)| StoredWaypoint {
        goal,
        line,
        dwell_ms,
    })
}

fn arb_state() -> impl Strategy<Value = State> {
    prop_oneof![
        Just(State::Starting),
        Just(State::Idle),
        Just(State::Moving),
        Just(State::Stopped),
        Just(State::Holding),
        Just(State::Detached),
    ]
}

fn arb_reason() -> impl Strategy<Value = Reason> {
    prop_oneof![
        any::<u8>().prop_map(|joint| Reason::JointLimit { joint }),
        Just(Reason::OutOfReach),
        Just(Reason::TooClose),
        Just(Reason::PitchInfeasible),
        any::<u8>().prop_map(|joint| Reason::Unsolvable { joint }),
        Just(Reason::Busy),
        Just(Reason::Stopped),
        Just(Reason::Detached),
        Just(Reason::InvalidConfig),
        Just(Reason::StorageFailed),
        Just(Reason::DurationTooLong),
        Just(Reason::ProgramRunning),
        Just(Reason::NoProgram),
        Just(Reason::ProgramTooLong),
        Just(Reason::InvalidProgram),
        Just(Reason::UploadNotBegun),
        any::<u8>().prop_map(|expected| Reason::UploadOutOfOrder { expected }),
        any::<u8>().prop_map(|received| Reason::UploadIncomplete { received }),
        Just(Reason::ProgramCrc),
        any::<u8>().prop_map(|waypoint| Reason::ProgramInfeasible { waypoint }),
        Just(Reason::ProgramNotStored),
        Just(Reason::Moving),
    ]
}

pub(super) fn arb_device() -> impl Strategy<Value = DeviceMessage> {
    let chip = prop_oneof![
        Just(Chip::Esp32c3),
        Just(Chip::Esp32),
        Just(Chip::Simulator),
        Just(Chip::Virtual)
    ];
    prop_oneof![
        (
            any::<u8>(),
            any::<[u8; 3]>(),
            chip,
            any::<[u16; 4]>(),
            any::<u8>(),
            (any::<u32>(), any::<bool>())
        )
            .prop_map(|(protocol, firmware, chip, g, tick_hz, (commit, dirty))| {
                DeviceMessage::Hello(DeviceInfo {
                    protocol,
                    firmware,
                    chip,
                    geometry: Geometry {
                        base_height: g[0],
                        l1: g[1],
                        l2: g[2],
                        l3: g[3],
                    },
                    tick_hz,
                    build: Build { commit, dirty },
                })
            }),
        any::<u16>().prop_map(|seq| DeviceMessage::Ack { seq }),
        (any::<u16>(), arb_reason()).prop_map(|(seq, reason)| DeviceMessage::Nack { seq, reason }),
        (
            any::<u16>(),
            arb_state(),
            any::<u8>(),
            any::<[i16; 6]>(),
            any::<[u16; 6]>(),
            any::<u16>()
        )
            .prop_map(|(seq, state, flags, joints, pulses_us, rx_errors)| {
                DeviceMessage::Status(Status {
                    seq,
                    state,
                    flags: Flags(flags),
                    joints,
                    pulses_us,
                    rx_errors,
                })
            }),
        arb_item().prop_map(DeviceMessage::Config),
        (
            "[ -~]{0,24}",
            any::<u8>(),
            any::<u32>(),
            any::<bool>(),
            any::<u8>()
        )
            .prop_map(|(name, waypoints, crc, running, waypoint)| {
                DeviceMessage::Program(ProgramInfo {
                    name: ProgramName::new(&name).unwrap(),
                    waypoints,
                    crc,
                    running,
                    waypoint,
                })
            }),
    ]
}

#[test]
fn every_message_round_trips() {
    let (host, device) = all_messages();
    for (name, m) in host {
        assert_eq!(decode::<HostMessage>(&frame(&m)), Ok(m), "{name}");
    }
    for (name, m) in device {
        assert_eq!(decode::<DeviceMessage>(&frame(&m)), Ok(m), "{name}");
    }
}

#[test]
fn the_largest_messages_fit() {
    // Every integer at the value whose varint is longest.
    let worst_joint = JointConfig {
        min_cdeg: i16::MIN,
        max_cdeg: i16::MIN,
        home_cdeg: i16::MIN,
        park_cdeg: i16::MIN,
        pulse_at_zero_us: i16::MIN,
        us_per_deg_milli: u16::MAX,
        reversed: true,
        min_us: u16::MAX,
        max_us: u16::MAX,
        max_speed_dps: u16::MAX,
    };
    let status = DeviceMessage::Status(Status {
        seq: u16::MAX,
        state: State::Detached,
        flags: Flags(u8::MAX),
        joints: [i16::MIN; 6],
        pulses_us: [u16::MAX; 6],
        rx_errors: u16::MAX,
    });
    let config = HostMessage::SetConfig {
        seq: u16::MAX,
        item: ConfigItem::Joint {
            joint: u8::MAX,
            config: worst_joint,
        },
    };
    let set_joints = HostMessage::SetJoints {
        seq: u16::MAX,
        joints: [i16::MIN; 6],
        duration_ms: Some(u16::MAX),
    };
    let worst_name = ProgramName::new(&"~".repeat(24)).unwrap();
    let begin = HostMessage::BeginProgram {
        seq: u16::MAX,
        count: u8::MAX,
        name: worst_name,
        limits: StoredLimits {
            speed_cdeg_s: u32::MAX,
            accel_cdeg_s2: u32::MAX,
            line_speed_tenth_mm_s: u32::MAX,
            line_accel_tenth_mm_s2: u32::MAX,
        },
    };
    let waypoint = HostMessage::ProgramWaypoint {
        seq: u16::MAX,
        index: u8::MAX,
        waypoint: StoredWaypoint {
            goal: StoredGoal::Tip {
                x: i16::MIN,
                y: i16::MIN,
                z: i16::MIN,
                pitch: Some(i16::MIN),
                wrist_roll: Some(i16::MIN),
                gripper: Some(i16::MIN),
            },
            line: true,
            dwell_ms: u32::MAX,
        },
    };
    let program = DeviceMessage::Program(ProgramInfo {
        name: worst_name,
        waypoints: u8::MAX,
        crc: u32::MAX,
        running: true,
        waypoint: u8::MAX,
    });
    let mut buf = [0u8; 256];
    let sizes = [
        postcard::to_slice(&status, &mut buf).unwrap().len(),
        postcard::to_slice(&config, &mut buf).unwrap().len(),
        postcard::to_slice(&set_joints, &mut buf).unwrap().len(),
        postcard::to_slice(&begin, &mut buf).unwrap().len(),
        postcard::to_slice(&waypoint, &mut buf).unwrap().len(),
        postcard::to_slice(&program, &mut buf).unwrap().len(),
    ];
    assert_eq!(sizes, [45, 34, 26, 50, 33, 34]);
    assert!(sizes.iter().all(|&n| n <= MAX_MESSAGE));
    // On the wire: + version, CRC, COBS byte, two zeros.
    assert_eq!(frame(&set_joints).len(), 26 + 1 + 4 + 1 + 2);
}

#[test]
fn decoder_takes_any_chunking() {
    let (host, _) = all_messages();
    let mut stream = Vec::new();
    stream.extend_from_slice(b"M114\r\n");
    for (_, m) in &host {
        stream.extend_from_slice(&frame(m));
    }
    stream.extend_from_slice(b"g28\n");
    let expect = host.len() + 2;
    // All at once, byte by byte, and every two-piece split.
    for split in 0..=stream.len() {
        let mut decoder = Decoder::<HostMessage>::new();
        let mut got = Vec::new();
        let mut lines = Vec::new();
        let (a, b) = stream.split_at(split);
        for chunk in [a, b] {
            decoder.feed(chunk, |r| match r {
                Received::Message(m) => got.push(m),
                Received::Line(l) => lines.push(std::string::String::from(l)),
                Received::Error(e) => panic!("{e}"),
            });
        }
        assert_eq!(got.len() + lines.len(), expect, "split at {split}");
        assert_eq!(lines, ["M114", "g28"]);
        assert!(got.iter().zip(&host).all(|(g, (_, h))| g == h));
    }
}

fn events(bytes: &[u8]) -> Vec<std::string::String> {
    let mut decoder = Decoder::<HostMessage>::new();
    let mut out = Vec::new();
    decoder.feed(bytes, |r| {
        out.push(match r {
            Received::Message(m) => std::format!("msg {m:?}"),
            Received::Line(l) => std::format!("line {l}"),
            Received::Error(e) => std::format!("error {e:?}"),
        });
    });
    out
}

#[test]
fn decoder_errors_and_resync() {
    let hb = frame(&HostMessage::Heartbeat { seq: 7 });
    // Flipped CRC byte.
    let mut bad = hb.clone();
    bad[6] ^= 0x01;
    assert_eq!(events(&bad), ["error Crc"]);
    // Garbage (no zeros) then a good frame: the garbage is a text line that never ends, dropped
    // by the frame's leading zero.
    let mut s = std::vec![0x55u8; 200];
    s.extend_from_slice(&hb);
    assert_eq!(events(&s), ["msg Heartbeat { seq: 7 }"]);
    // A frame that lost its leading zero costs itself only.
    let mut s = hb[1..].to_vec();
    s.extend_from_slice(&hb);
    assert_eq!(events(&s), ["msg Heartbeat { seq: 7 }"]);
    // A frame that lost its trailing zero is ended by the next one's leading zero; every zero
    // ends one frame and begins the next, so the frames after it all arrive.
    let mut s = hb[..hb.len() - 1].to_vec();
    s.extend_from_slice(&frame(&HostMessage::Heartbeat { seq: 8 }));
    s.extend_from_slice(&frame(&HostMessage::Heartbeat { seq: 9 }));
    assert_eq!(
        events(&s),
        [
            "msg Heartbeat { seq: 7 }",
            "msg Heartbeat { seq: 8 }",
            "msg Heartbeat { seq: 9 }"
        ]
    );
    // A frame cut short (its tail and closing zero lost) costs itself only: one error, then the
    // next frame, not the one after it.
    let mut s = hb[..hb.len() - 4].to_vec();
    s.extend_from_slice(&frame(&HostMessage::Heartbeat { seq: 8 }));
    s.extend_from_slice(&frame(&HostMessage::Heartbeat { seq: 9 }));
    assert_eq!(
        events(&s),
        [
            "error Cobs",
            "msg Heartbeat { seq: 8 }",
            "msg Heartbeat { seq: 9 }"
        ]
    );
    // Frames sent back to back with a single zero between them also decode.
    let mut s = hb.clone();
    s.extend_from_slice(&frame(&HostMessage::Heartbeat { seq: 8 })[1..]);
    assert_eq!(
        events(&s),
        ["msg Heartbeat { seq: 7 }", "msg Heartbeat { seq: 8 }"]
    );
    // Two frames run together with one zero lost between them: one CRC error.
    let mut s = hb[..hb.len() - 1].to_vec();
    s.extend_from_slice(&hb[1..]);
    s.extend_from_slice(&hb);
    assert_eq!(events(&s), ["error Crc", "msg Heartbeat { seq: 7 }"]);
    // Too long, then fine again.
    let mut s = std::vec![0u8];
    s.extend(std::iter::repeat_n(0x11u8, MAX_ENCODED + 10));
    s.push(0);
    s.extend_from_slice(&hb);
    assert_eq!(
        events(&s),
        ["error FrameTooLong", "msg Heartbeat { seq: 7 }"]
    );
    // COBS block running past the end.
    assert_eq!(events(&[0, 0x09, 0x01, 0x02, 0]), ["error Cobs"]);
    // Too short for a CRC.
    assert_eq!(events(&[0, 0x03, 0x01, 0x06, 0]), ["error TooShort"]);
}

/// A frame around `body` with a correct CRC, for version and postcard errors.
fn raw_frame(body_without_crc: &[u8]) -> Vec<u8> {
    let mut body = body_without_crc.to_vec();
    body.extend_from_slice(&crc32(body_without_crc).to_le_bytes());
    let mut out = std::vec![0u8; body.len() + 8];
    out[0] = 0;
    let n = super::frame::tests_support::cobs(&body, &mut out[1..]);
    out.truncate(n + 1);
    out.push(0);
    out
}

#[test]
fn version_and_body_errors() {
    assert_eq!(
        events(&raw_frame(&[0x01, 0x06, 0x07])),
        ["error Version { found: 1 }"]
    );
    assert_eq!(
        events(&raw_frame(&[0x02, 0x06, 0x07])),
        ["error Version { found: 2 }"]
    );
    assert_eq!(
        events(&raw_frame(&[0x04, 0x06, 0x07])),
        ["error Version { found: 4 }"]
    );
    // Variant 200 does not exist.
    assert_eq!(
        events(&raw_frame(&[0x03, 0xC8, 0x01, 0x07])),
        ["error Malformed"]
    );
    // A bool that is 2.
    assert_eq!(
        events(&raw_frame(&[0x03, 0x05, 0x01, 0x02, 0xF4, 0x03, 0x02])),
        ["error Malformed"]
    );
    // Heartbeat truncated (no seq), and one with a byte too many.
    assert_eq!(events(&raw_frame(&[0x03, 0x06])), ["error Malformed"]);
    assert_eq!(
        events(&raw_frame(&[0x03, 0x06, 0x07, 0x07])),
        ["error TrailingBytes"]
    );
    // The same body with the right version decodes: the helper is sound.
    assert_eq!(
        events(&raw_frame(&[0x03, 0x06, 0x07])),
        ["msg Heartbeat { seq: 7 }"]
    );
}

#[test]
fn text_lines() {
    assert_eq!(events(b"M114\r\n\r\n\nG28\r"), ["line M114", "line G28"]);
    assert_eq!(events(b"caf\xC3\xA9\n"), ["error LineNotText"]);
    assert_eq!(events(b"a\x07b\n"), ["error LineNotText"]);
    let long = std::vec![b'x'; MAX_LINE + 1];
    let mut s = long.clone();
    s.extend_from_slice(b"\nM0\n");
    assert_eq!(events(&s), ["error LineTooLong", "line M0"]);
    let mut s = long[..MAX_LINE].to_vec();
    s.push(b'\n');
    assert_eq!(events(&s).len(), 1);
    assert!(events(&s)[0].starts_with("line xxx"));
    // A partial line before a frame is dropped silently.
    let mut s = b"G0 X1".to_vec();
    s.extend_from_slice(&frame(&HostMessage::Home { seq: 1 }));
    assert_eq!(events(&s), ["msg Home { seq: 1 }"]);
    assert!(DecodeError::LineNotText.is_text() && !DecodeError::Crc.is_text());
    // Text after a frame is still text.
    let mut s = frame(&HostMessage::Home { seq: 1 });
    s.extend_from_slice(b"M114\r\nG28\n");
    assert_eq!(events(&s), ["msg Home { seq: 1 }", "line M114", "line G28"]);
}

#[test]
fn a_stray_zero_does_not_deafen_the_console() {
    // Ctrl-@ in a terminal, then a command typed: answered at once.
    assert_eq!(events(b"\0M114\r\n"), ["line M114"]);
    // Ctrl-@ then Enter, then a command.
    assert_eq!(events(b"\0\r\nM114\r\nG28\r"), ["line M114", "line G28"]);
    // Zeros sprinkled through typing.
    assert_eq!(events(b"M1\x0014\r\n\0\0G28\n"), ["line 14", "line G28"]);
    // An overlong typed line after a zero is refused as a line, and the next one is served.
    let mut s = std::vec![0u8];
    s.extend(std::iter::repeat_n(b'x', MAX_LINE + 1));
    s.extend_from_slice(b"\nM0\n");
    assert_eq!(events(&s), ["error LineTooLong", "line M0"]);
}

#[test]
fn silence_ends_an_unfinished_frame() {
    let mut decoder = Decoder::<HostMessage>::new();
    assert_eq!(decoder.expire(), None, "text mode: nothing to drop");
    // Noise with a zero, then binary bytes that never end.
    decoder.feed(b"\x13\x00\x81\x02\xFF", |r| panic!("{r:?}"));
    assert!(decoder.is_binary() && decoder.is_mid_message());
    assert_eq!(decoder.expire(), Some(DecodeError::FrameTimeout));
    assert!(!decoder.is_binary() && !decoder.is_mid_message());
    // Text is served again, and so are frames.
    let mut got = Vec::new();
    decoder.feed(b"M114\n", |r| got.push(std::format!("{r:?}")));
    decoder.feed(&frame(&HostMessage::Home { seq: 3 }), |r| {
        got.push(std::format!("{r:?}"));
    });
    assert_eq!(got, ["Line(\"M114\")", "Message(Home { seq: 3 })"]);
    // After a complete frame the decoder waits in binary mode; silence returns it to text with
    // nothing dropped.
    assert!(decoder.is_binary());
    assert_eq!(decoder.expire(), None);
    assert!(!decoder.is_binary());
    // A partial typed line survives the expiry (a person typing slowly).
    decoder.feed(b"G2", |r| panic!("{r:?}"));
    assert_eq!(decoder.expire(), None);
    let mut line = None;
    decoder.feed(b"8\r", |r| line = Some(std::format!("{r:?}")));
    assert_eq!(line.as_deref(), Some("Line(\"G28\")"));
}

#[test]
fn no_real_frame_passes_for_a_typed_line() {
    // Every frame's bytes before any line end hold a non-printable byte: fed whole, byte by
    // byte, each decodes as itself and never as a line, whatever precedes it.
    let (host, device) = all_messages();
    for (_, m) in &host {
        let f = frame(m);
        let cases: [Vec<u8>; 4] = [
            f.clone(),
            [&[0u8][..], &f[1..]].concat(),
            [&b"M114\r\n"[..], &f].concat(),
            [&b"\0M114\r\n"[..], &f].concat(),
        ];
        for s in cases {
            let mut got = Vec::new();
            let mut decoder = Decoder::<HostMessage>::new();
            decoder.feed(&s, |r| match r {
                Received::Message(x) => got.push(x),
                Received::Line(l) => assert_eq!(l, "M114", "{m:?} read as a line"),
                Received::Error(e) => panic!("{m:?} in {s:02X?}: {e}"),
            });
            assert_eq!(got, [*m], "{m:?} in {s:02X?}");
        }
    }
    for (_, m) in &device {
        let f = frame(m);
        let mut decoder = Decoder::<DeviceMessage>::new();
        let mut got = Vec::new();
        decoder.feed(&f, |r| {
            if let Received::Message(x) = r {
                got.push(x);
            } else {
                panic!("{m:?}: {r:?}");
            }
        });
        assert_eq!(got, [*m]);
    }
}

#[test]
fn encode_errors() {
    let mut small = [0u8; 8];
    assert_eq!(
        encode(&HostMessage::Heartbeat { seq: 7 }, &mut small),
        Err(EncodeError::BufferTooSmall)
    );
    let mut exact = [0u8; 10];
    assert_eq!(
        encode(&HostMessage::Heartbeat { seq: 7 }, &mut exact),
        Ok(10)
    );
    assert!(!EncodeError::MessageTooLarge.to_string().is_empty());
    assert!(!DecodeError::Version { found: 3 }.to_string().is_empty());
}

proptest! {
    #[test]
    fn any_host_message_round_trips(m in arb_host()) {
        let f = frame(&m);
        prop_assert!(f.len() <= MAX_FRAME);
        prop_assert_eq!(f.iter().filter(|&&b| b == 0).count(), 2);
        prop_assert_eq!(decode::<HostMessage>(&f), Ok(m));
    }

    #[test]
    fn any_device_message_round_trips(m in arb_device()) {
        let f = frame(&m);
        prop_assert!(f.len() <= MAX_FRAME);
        prop_assert_eq!(decode::<DeviceMessage>(&f), Ok(m));
    }
}

#[test]
fn paper_config_matches_the_paper_arm() {
    let c = DeviceConfig::paper();
    assert_eq!(c.validate(), Ok(()));
    let arm = c.to_arm();
    let paper = crate::Arm::paper();
    assert_eq!(
        (arm.base_height, arm.l1, arm.l2, arm.l3),
        (11.0, 12.0, 12.0, 12.5)
    );
    for i in 0..6 {
        assert!((arm.limits[i].min - paper.limits[i].min).abs() < 1e-4);
        assert!((arm.limits[i].max - paper.limits[i].max).abs() < 1e-4);
    }
    // Pulses agree to well under one LEDC step (1.22 µs) over the whole range.
    for k in 0..=180 {
        let a = (k as f32 - 90.0).to_radians();
        let j = crate::Joints::new(a, (k as f32).to_radians(), a, a);
        let pose = crate::Pose::new(j, a, (k as f32).to_radians());
        let ours = arm.calibration.pulses_us(pose).unwrap();
        let theirs = paper.calibration.pulses_us(pose).unwrap();
        for (x, y) in ours.iter().zip(theirs) {
            assert!((x - y).abs() < 0.05, "{x} vs {y}");
        }
    }
    assert_eq!(DeviceConfig::from_arm(&arm, 90, c.watchdog), c);
}

#[test]
fn config_rules() {
    use config::ConfigError as E;
    let c = DeviceConfig::paper();
    let joint = |f: fn(&mut JointConfig)| {
        let mut j = c.joints[2];
        f(&mut j);
        c.with_item(&ConfigItem::Joint {
            joint: 2,
            config: j,
        })
    };
    let elbow = crate::Joint::Elbow;
    assert_eq!(
        joint(|j| j.min_cdeg = 9100),
        Err(E::LimitOrder { joint: elbow })
    );
    assert_eq!(
        joint(|j| j.home_cdeg = 9100),
        Err(E::HomeOutsideLimits { joint: elbow })
    );
    assert_eq!(
        joint(|j| j.park_cdeg = -9100),
        Err(E::ParkOutsideLimits { joint: elbow })
    );
    assert_eq!(
        joint(|j| j.us_per_deg_milli = 0),
        Err(E::Servo { joint: elbow })
    );
    assert_eq!(joint(|j| j.max_us = 30_000), Err(E::Servo { joint: elbow }));
    assert!(
        matches!(
            joint(|j| j.pulse_at_zero_us = 1600),
            Err(E::Arm(crate::ArmError::LimitBeyondServo(
                crate::servo::ServoError::PulseOutOfRange { joint, .. }
            ))) if joint == elbow
        ),
        "{:?}",
        joint(|j| j.pulse_at_zero_us = 1600)
    );
    // A range wider than a full turn is refused for that reason, not another (`M250 J4 K1
    // L-200 U200`: the servo's 1 µs/° would fit it).
    let wide = joint(|j| {
        j.us_per_deg_milli = 1;
        j.min_cdeg = -20_000;
        j.max_cdeg = 20_000;
    });
    let Err(E::Arm(crate::ArmError::InvalidLimit {
        joint: j, problem, ..
    })) = wide
    else {
        panic!("{wide:?}");
    };
    assert_eq!(
        (j, problem),
        (elbow, crate::arm::LimitProblem::WiderThanTurn)
    );
    let text = std::format!("{:#}", wide.unwrap_err());
    assert!(
        text.contains("more than a full turn") && text.is_ascii(),
        "{text}"
    );
    assert_eq!(
        joint(|j| j.max_speed_dps = 0),
        Err(E::Speed { joint: elbow })
    );
    assert_eq!(
        joint(|j| j.max_speed_dps = 601),
        Err(E::Speed { joint: elbow })
    );
    assert!(
        joint(|j| j.reversed = true).is_ok(),
        "symmetric range: still fits"
    );
    assert_eq!(
        c.with_item(&ConfigItem::Joint {
            joint: 6,
            config: c.joints[0]
        }),
        Err(E::UnknownJoint { joint: 6 })
    );
    let geometry = |f: fn(&mut Geometry)| {
        let mut g = c.geometry;
        f(&mut g);
        c.with_item(&ConfigItem::Geometry(g))
    };
    for (bad, name) in [
        (geometry(|g| g.l2 = 0), "l2"),
        (geometry(|g| g.l1 = 9), "l1"),
        (geometry(|g| g.l3 = 50_001), "l3"),
        (geometry(|g| g.base_height = 50_001), "base_height"),
    ] {
        assert!(
            matches!(bad, Err(E::Arm(crate::ArmError::InvalidLength { name: n, .. })) if n == name),
            "{name}: {bad:?}"
        );
    }
    assert!(geometry(|g| g.l1 = 10).is_ok() && geometry(|g| g.l3 = 50_000).is_ok());
    let w = |timeout_ms| {
        c.with_item(&ConfigItem::Watchdog(WatchdogConfig {
            timeout_ms,
            action: WatchdogAction::Hold,
        }))
    };
    assert_eq!(w(10), Err(E::Watchdog));
    assert_eq!(w(60_001), Err(E::Watchdog));
    assert!(w(0).is_ok() && w(40).is_ok() && w(60_000).is_ok());
    for e in [E::Watchdog, E::UnknownJoint { joint: 9 }] {
        assert!(!e.to_string().is_empty());
    }
    assert_eq!(c.items().len(), 9);
}

#[test]
fn unit_conversions_round_and_saturate() {
    use config::{cdeg_to_rad, cm_to_tenth_mm, rad_to_cdeg, tenth_mm_to_cm};
    assert_eq!(rad_to_cdeg(cdeg_to_rad(-9000)), -9000);
    assert_eq!(rad_to_cdeg(90.004f32.to_radians()), 9000);
    assert_eq!(rad_to_cdeg(90.006f32.to_radians()), 9001);
    assert_eq!(rad_to_cdeg(1e9), i16::MAX);
    assert_eq!(rad_to_cdeg(-1e9), i16::MIN);
    assert_eq!(rad_to_cdeg(f32::NAN), 0);
    assert_eq!(cm_to_tenth_mm(12.345), 1235);
    assert_eq!(tenth_mm_to_cm(1250), 12.5);
    for r in [
        Reason::JointLimit { joint: 9 },
        Reason::Unsolvable { joint: 1 },
        Reason::Busy,
    ] {
        assert!(r.to_string().is_ascii(), "text replies stay ASCII");
        assert!(!r.code().is_empty());
    }
    assert_eq!(State::Holding.name(), "holding");
    assert_eq!(Chip::Virtual.name(), "virtual");
    assert!(Flags(Flags::WATCHDOG | Flags::RX_ERROR).contains(Flags::WATCHDOG));
    assert_eq!(HostMessage::Hello { version: 1 }.seq(), None);
    assert_eq!(HostMessage::Stop { seq: 4 }.seq(), Some(4));
}

#[test]
fn a_build_reads_and_prints_as_its_commit_and_dirty_flag() {
    let b = Build::parse("3b68752a-dirty").unwrap();
    assert_eq!(
        b,
        Build {
            commit: 0x3b68_752a,
            dirty: true
        }
    );
    assert_eq!(b.to_string(), "3b68752a-dirty");
    assert_eq!(Build::parse("3B68752A").unwrap().to_string(), "3b68752a");
    assert_eq!(Build::parse("0000000a").unwrap().to_string(), "0000000a");
    assert_eq!(Build::parse("unknown"), Some(Build::UNKNOWN));
    assert_eq!(Build::UNKNOWN.to_string(), "unknown");
    for bad in [
        "",
        "3b68752",
        "3b68752a0",
        "3b68752g",
        "3b68752a-dirt",
        "3b68752a+dirty",
        "UNKNOWN",
    ] {
        assert_eq!(Build::parse(bad), None, "{bad:?}");
    }
}
