//! Corruption campaign: frames with flipped bits, cut short, with bytes deleted or inserted, and
//! streams of pure noise, fed to a [`Decoder`] in random chunks. The decoder must never panic,
//! never yield a message that was not sent intact, and must be back in step for the very next
//! frame: a damaged frame costs only itself.
//!
//! Deterministic (fixed seed), so CI sees the same cases every run. The counts are printed:
//!
//! ```text
//! cargo test -p ik-core --release --lib proto::campaign -- --nocapture
//! PROTO_CAMPAIGN_CASES=1000000 cargo test -p ik-core --release --lib proto::campaign -- --nocapture
//! ```

use core::cell::Cell;
use std::vec::Vec;

use ::campaign::Campaign;
use proptest::prelude::*;
use proptest::test_runner::TestRunner;
use serde::Serialize;
use serde::de::DeserializeOwned;

use super::tests::{arb_device, arb_host};
use super::*;

/// What is done to a frame.
#[derive(Clone, Debug)]
enum Damage {
    /// Flip these bits (byte position taken modulo the frame length, bit 0–7).
    Flip(Vec<(usize, u8)>),
    /// Keep only this many bytes (modulo the length).
    Truncate(usize),
    /// Remove `count` bytes from `at`.
    Delete { at: usize, count: usize },
    /// Insert these bytes at `at`.
    Insert { at: usize, bytes: Vec<u8> },
    /// Overwrite bytes at positions with values.
    Overwrite(Vec<(usize, u8)>),
    /// Noise before the intact frame (the frame itself may then be accepted).
    NoiseBefore(Vec<u8>),
}

fn damage() -> impl Strategy<Value = Damage> {
    prop_oneof![
        3 => proptest::collection::vec((any::<usize>(), 0u8..8), 1..=8).prop_map(Damage::Flip),
        1 => any::<usize>().prop_map(Damage::Truncate),
        1 => (any::<usize>(), 1usize..8).prop_map(|(at, count)| Damage::Delete { at, count }),
        1 => (any::<usize>(), proptest::collection::vec(any::<u8>(), 1..8))
            .prop_map(|(at, bytes)| Damage::Insert { at, bytes }),
        1 => proptest::collection::vec((any::<usize>(), any::<u8>()), 1..6)
            .prop_map(Damage::Overwrite),
        1 => proptest::collection::vec(any::<u8>(), 0..200).prop_map(Damage::NoiseBefore),
    ]
}

/// The damaged bytes, and whether the damage was noise around an untouched frame.
fn apply(frame: &[u8], d: &Damage) -> (Vec<u8>, bool) {
    let n = frame.len();
    let mut out = frame.to_vec();
    match d {
        Damage::Flip(flips) => {
            for &(at, bit) in flips {
                out[at % n] ^= 1 << bit;
            }
        }
        Damage::Truncate(k) => out.truncate(k % n),
        Damage::Delete { at, count } => {
            let at = at % n;
            let end = (at + count).min(n);
            out.drain(at..end);
        }
        Damage::Insert { at, bytes } => {
            let at = at % (n + 1);
            out.splice(at..at, bytes.iter().copied());
        }
        Damage::Overwrite(writes) => {
            for &(at, value) in writes {
                out[at % n] = value;
            }
        }
        Damage::NoiseBefore(noise) => {
            let mut v = noise.clone();
            v.extend_from_slice(frame);
            return (v, true);
        }
    }
    (out, false)
}

#[derive(Default)]
struct Counts {
    cases: Cell<u64>,
    corrupted_frames: Cell<u64>,
    unchanged: Cell<u64>,
    accepted_corrupt: Cell<u64>,
    accepted_intact: Cell<u64>,
    resynced: Cell<u64>,
    errors: Cell<u64>,
    lines: Cell<u64>,
    lines_that_parse: Cell<u64>,
    bytes: Cell<u64>,
}

fn bump(c: &Cell<u64>, by: u64) {
    c.set(c.get() + by);
}

fn frame_of<M: Serialize>(m: &M) -> Vec<u8> {
    let mut buf = [0u8; MAX_FRAME];
    let n = encode(m, &mut buf).expect("every message fits");
    buf[..n].to_vec()
}

/// One case: damaged frame, then two sentinel frames, in chunks.
fn run_case<M>(
    message: &M,
    sentinels: [&M; 2],
    d: &Damage,
    chunks: &[usize],
    counts: &Counts,
) -> Result<(), TestCaseError>
where
    M: Serialize + DeserializeOwned + PartialEq + core::fmt::Debug,
{
    prop_assume!(message != sentinels[0] && message != sentinels[1]);
    let original = frame_of(message);
    let (damaged, noise) = apply(&original, d);
    let mut stream = damaged;
    stream.extend_from_slice(&frame_of(sentinels[0]));
    stream.extend_from_slice(&frame_of(sentinels[1]));
    // The frame is still intact when all of it, both zeros included, survives somewhere in the
    // stream: after noise, or when the damage only removed its closing zero (the next frame's
    // opening zero closes it) or added one. Anything else is a corrupted frame.
    let intact = stream.windows(original.len()).any(|w| w == &original[..]);
    if intact && !noise {
        bump(&counts.unchanged, 1);
    } else if !intact {
        bump(&counts.corrupted_frames, 1);
    }
    bump(&counts.bytes, stream.len() as u64);

    let mut decoder = Decoder::<M>::new();
    let mut got: Vec<M> = Vec::new();
    let mut rest = &stream[..];
    let mut i = 0;
    while !rest.is_empty() {
        let take = chunks[i % chunks.len()].clamp(1, rest.len());
        i += 1;
        let (chunk, tail) = rest.split_at(take);
        rest = tail;
        decoder.feed(chunk, |r| match r {
            Received::Message(m) => got.push(m),
            Received::Line(l) => {
                bump(&counts.lines, 1);
                if matches!(text::parse(l), Ok(Some(_))) {
                    bump(&counts.lines_that_parse, 1);
                }
            }
            Received::Error(_) => bump(&counts.errors, 1),
        });
    }
    for m in &got {
        if m == message {
            prop_assert!(
                intact,
                "accepted a corrupted frame: {:?} from {:02X?}",
                m,
                stream
            );
            bump(&counts.accepted_intact, 1);
        } else {
            prop_assert!(
                sentinels.contains(&m),
                "accepted a message never sent: {:?} from {:02X?}",
                m,
                stream
            );
        }
    }
    let corrupt_accepted = got.iter().filter(|m| *m == message && !intact).count() as u64;
    bump(&counts.accepted_corrupt, corrupt_accepted);
    // Every zero ends one frame and begins the next, so damage costs only the damaged frame: the
    // very next one, and the one after, both arrive.
    let n = got.len();
    prop_assert!(
        n >= 2 && got[n - 2] == *sentinels[0] && got[n - 1] == *sentinels[1],
        "the frames after {d:?} did not both arrive: {got:?}"
    );
    bump(&counts.resynced, 1);
    Ok(())
}

/// This campaign's size (`PROTO_CAMPAIGN_CASES`, default 20 000).
const CAMPAIGN: Campaign = Campaign {
    variable: "PROTO_CAMPAIGN_CASES",
    default_cases: 20_000,
};

fn cases() -> u32 {
    CAMPAIGN.cases()
}

fn runner(seed: u8) -> TestRunner {
    CAMPAIGN.runner(seed)
}

fn report(direction: &str, c: &Counts) {
    std::println!(
        "campaign {direction}: {} cases, {} corrupted frames tried, {} accepted from corrupted \
         bytes, {} intact frames accepted after noise, {} resynced, {} decode errors, {} \
         left intact (only a delimiter hit), {} noise lines ({} parse as commands), {} bytes",
        c.cases.get(),
        c.corrupted_frames.get(),
        c.accepted_corrupt.get(),
        c.accepted_intact.get(),
        c.resynced.get(),
        c.errors.get(),
        c.unchanged.get(),
        c.lines.get(),
        c.lines_that_parse.get(),
        c.bytes.get(),
    );
}

#[test]
fn corrupted_host_frames_are_never_accepted() {
    let counts = Counts::default();
    let s = [
        HostMessage::Heartbeat { seq: 0xA5A5 },
        HostMessage::Heartbeat { seq: 0x5A5A },
    ];
    let strategy = (
        arb_host(),
        damage(),
        proptest::collection::vec(1usize..40, 1..6),
    );
    runner(1)
        .run(&strategy, |(m, d, chunks)| {
            bump(&counts.cases, 1);
            run_case(&m, [&s[0], &s[1]], &d, &chunks, &counts)
        })
        .unwrap();
    report("host->device", &counts);
    assert_eq!(counts.accepted_corrupt.get(), 0);
    assert!(counts.corrupted_frames.get() > u64::from(cases()) / 2);
}

#[test]
fn corrupted_device_frames_are_never_accepted() {
    let counts = Counts::default();
    let s = [
        DeviceMessage::Ack { seq: 0xA5A5 },
        DeviceMessage::Ack { seq: 0x5A5A },
    ];
    let strategy = (
        arb_device(),
        damage(),
        proptest::collection::vec(1usize..40, 1..6),
    );
    runner(2)
        .run(&strategy, |(m, d, chunks)| {
            bump(&counts.cases, 1);
            run_case(&m, [&s[0], &s[1]], &d, &chunks, &counts)
        })
        .unwrap();
    report("device->host", &counts);
    assert_eq!(counts.accepted_corrupt.get(), 0);
}

#[test]
fn pure_noise_yields_nothing() {
    let runs = Cell::new(0u64);
    let bytes = Cell::new(0u64);
    let accepted = Cell::new(0u64);
    // Noise rich in zeros (frame boundaries) and in line ends: a fifth of the bytes each.
    let noise = proptest::collection::vec(any::<u16>(), 0..512).prop_map(|v| {
        v.into_iter()
            .map(|w| match w % 5 {
                0 => 0,
                1 => b'\n',
                _ => (w >> 8) as u8,
            })
            .collect::<Vec<u8>>()
    });
    // A quarter as many cases: each is a few hundred bytes through two decoders.
    CAMPAIGN
        .runner_with_cases(3, (cases() / 4).max(1))
        .run(&noise, |noise| {
            bump(&runs, 1);
            bump(&bytes, noise.len() as u64);
            let mut host = Decoder::<HostMessage>::new();
            let mut device = Decoder::<DeviceMessage>::new();
            for &b in &noise {
                if let Some(Received::Message(_)) = host.push(b) {
                    bump(&accepted, 1);
                }
                if let Some(Received::Message(_)) = device.push(b) {
                    bump(&accepted, 1);
                }
            }
            Ok(())
        })
        .unwrap();
    std::println!(
        "campaign noise: {} streams, {} bytes, {} messages accepted",
        runs.get(),
        bytes.get(),
        accepted.get()
    );
    assert_eq!(accepted.get(), 0);
}
