//! Which port holds the session: noise never takes it, a valid unit does and is answered, the
//! holder keeps it while it talks, and a silent holder hands it over.

use std::string::String;
use std::vec::Vec;

use proptest::prelude::*;

use super::*;
use crate::storage::MemoryStorage;
use crate::{Controller, Options};
use ik_core::proto::{Chip, DeviceMessage, HostMessage};

const USB: usize = 0;
const UART: usize = 1;

/// What the controller was fed, flattened: handovers as markers, bytes as they came.
#[derive(Debug, Default, PartialEq)]
struct Fed {
    handovers: Vec<usize>,
    bytes: Vec<u8>,
}

fn receive(ports: &mut Ports<2>, port: usize, bytes: &[u8], now_ms: u32) -> Fed {
    let mut fed = Fed::default();
    ports.receive(port, bytes, now_ms, |f| match f {
        Feed::Handover { port } => fed.handovers.push(port),
        Feed::Bytes(b) => fed.bytes.extend_from_slice(b),
    });
    fed
}

fn frame(m: &HostMessage) -> Vec<u8> {
    let mut buf = [0u8; proto::MAX_FRAME];
    let n = proto::encode(m, &mut buf).unwrap();
    buf[..n].to_vec()
}

/// Bytes a floating RX pin might pick up: anything, zeros and line ends included, but never a
/// valid command line (letters and `?`, the help command, are kept out of it) — a valid frame by
/// chance needs a CRC-32 match.
fn noise() -> impl Strategy<Value = Vec<u8>> {
    proptest::collection::vec(
        any::<u8>().prop_map(|b| {
            if b.is_ascii_alphabetic() || b == b'?' {
                b'#'
            } else {
                b
            }
        }),
        0..600,
    )
}

#[test]
fn a_valid_line_takes_the_session_and_reaches_the_controller_whole() {
    let mut ports = Ports::<2>::new();
    assert_eq!(ports.holder(), None);
    assert!(ports.replies_to(USB) && ports.replies_to(UART));
    // Typed slowly: nothing reaches the controller until the line is whole and valid.
    assert_eq!(receive(&mut ports, UART, b"M1", 10), Fed::default());
    let fed = receive(&mut ports, UART, b"14\r\nG0 X1", 20);
    assert_eq!(fed.handovers, [UART]);
    assert_eq!(fed.bytes, b"M114\r\nG0 X1");
    assert_eq!(ports.holder(), Some(UART));
    assert!(ports.replies_to(UART) && !ports.replies_to(USB));
    // From now on its bytes go straight through.
    assert_eq!(receive(&mut ports, UART, b"0\n", 30).bytes, b"0\n");
}

#[test]
fn blank_lines_comments_and_unknown_commands_do_not_take_it() {
    let mut ports = Ports::<2>::new();
    for line in [
        &b"\r\n"[..],
        b"   \n",
        b"; a comment\n",
        b"HELLO\n",
        b"G0 Xabc\n",
        b"\x01\x02\n",
    ] {
        assert_eq!(
            receive(&mut ports, UART, line, 0),
            Fed::default(),
            "{line:?}"
        );
    }
    assert_eq!(ports.holder(), None);
}

#[test]
fn a_valid_frame_takes_it_and_arrives_whole() {
    let mut ports = Ports::<2>::new();
    let hb = frame(&HostMessage::Heartbeat { seq: 9 });
    // Garbage first, then the frame split over two reads.
    let mut first = b"\x00\xff\x13".to_vec();
    first.extend_from_slice(&hb[..3]);
    assert_eq!(receive(&mut ports, USB, &first, 0), Fed::default());
    let fed = receive(&mut ports, USB, &hb[3..], 5);
    assert_eq!(fed.handovers, [USB]);
    // The controller's own decoder finds exactly that frame in what it was fed.
    let mut decoder = Decoder::<HostMessage>::new();
    let mut got = Vec::new();
    decoder.feed(&fed.bytes, |r| {
        if let Received::Message(m) = r {
            got.push(m);
        }
    });
    assert_eq!(got, [HostMessage::Heartbeat { seq: 9 }]);
}

#[test]
fn the_holder_keeps_it_while_it_talks_and_hands_it_over_after_silence() {
    let mut ports = Ports::<2>::new();
    receive(&mut ports, USB, b"M115\n", 1_000);
    assert_eq!(ports.holder(), Some(USB));
    // The other port's valid command is dropped while the holder is not silent…
    assert_eq!(
        receive(&mut ports, UART, b"M114\n", 1_000 + HANDOVER_MS - 1),
        Fed::default()
    );
    receive(&mut ports, USB, b"M114\n", 2_000);
    assert_eq!(
        receive(&mut ports, UART, b"M114\n", 2_000 + HANDOVER_MS - 1),
        Fed::default()
    );
    assert_eq!(ports.holder(), Some(USB));
    // …and taken once it has been silent for HANDOVER_MS, that command answered.
    let fed = receive(&mut ports, UART, b"M114\n", 2_000 + HANDOVER_MS);
    assert_eq!(fed.handovers, [UART]);
    assert_eq!(fed.bytes, b"M114\n");
    // The old holder is now only probed: noise from it goes nowhere, a valid unit waits for
    // the new holder's silence.
    assert_eq!(
        receive(&mut ports, USB, b"M114\n", 2_000 + HANDOVER_MS + 1),
        Fed::default()
    );
    assert_eq!(ports.holder(), Some(UART));
}

#[test]
fn noise_on_the_holder_does_not_keep_the_session() {
    let mut ports = Ports::<2>::new();
    receive(
        &mut ports, UART, b"M115
", 0,
    );
    // The UART goes on picking up bytes, none of them a valid unit: delivered (it holds the
    // session), but after HANDOVER_MS the USB takes over all the same.
    for t in (100..HANDOVER_MS + 200).step_by(100) {
        assert_eq!(
            receive(&mut ports, UART, b"\x00\xfe#\r\n", t).bytes.len(),
            5
        );
    }
    assert_eq!(
        receive(&mut ports, USB, b"M114\n", HANDOVER_MS + 200).handovers,
        [USB]
    );
}

#[test]
fn a_stray_zero_does_not_keep_a_typed_line_from_taking_it() {
    let mut ports = Ports::<2>::new();
    // A zero and a byte of noise: the probe is mid-frame, and a line typed at once is not one.
    assert_eq!(receive(&mut ports, UART, b"\x00\xfe", 0), Fed::default());
    assert_eq!(receive(&mut ports, UART, b"M114\n", 10), Fed::default());
    // After the frame silence the unfinished frame is dropped: the next line takes the session,
    // and arrives without the noise.
    let fed = receive(&mut ports, UART, b"M114\n", 10 + FRAME_SILENCE_MS);
    assert_eq!(fed.handovers, [UART]);
    assert_eq!(fed.bytes, b"M114\n");
}

#[test]
fn the_clock_may_wrap() {
    let mut ports = Ports::<2>::new();
    receive(&mut ports, USB, b"M115\n", u32::MAX - 10);
    assert_eq!(receive(&mut ports, UART, b"M114\n", 5), Fed::default());
    assert_eq!(
        receive(&mut ports, UART, b"M114\n", HANDOVER_MS).handovers,
        [UART]
    );
}

#[test]
fn an_overlong_line_ending_in_a_command_does_not_take_it() {
    let mut ports = Ports::<2>::new();
    let mut long = [b' '; 400].to_vec();
    long.extend_from_slice(b"M114\n");
    assert_eq!(receive(&mut ports, UART, &long, 0), Fed::default());
    // The next valid line still does.
    assert_eq!(receive(&mut ports, UART, b"M114\n", 1).handovers, [UART]);
}

/// With a real controller: noise on the UART, then a command on USB, then on the UART after
/// the USB's silence — each answer goes where the session is.
#[test]
fn the_controller_answers_the_port_that_holds_the_session() {
    let mut options = Options::new(Chip::Simulator);
    options.banner = false;
    let mut c = Controller::new(MemoryStorage::default(), options);
    let mut ports = Ports::<2>::new();
    let feed_at =
        |c: &mut Controller<MemoryStorage>, ports: &mut Ports<2>, port, bytes: &[u8], now| {
            c.tick(now);
            ports.receive(port, bytes, now, |f| match f {
                Feed::Handover { .. } => c.port_changed(),
                Feed::Bytes(b) => c.receive(b),
            });
            c.tick(now + 20);
            let out = String::from_utf8_lossy(c.output()).into_owned();
            let n = c.output().len();
            c.consume_output(n);
            out
        };
    let heard = feed_at(&mut c, &mut ports, UART, b"\x00\x7f\x00\xfe\r\n\x00", 0);
    assert!(!heard.contains("ok"), "noise was answered: {heard:?}");
    assert_eq!(ports.holder(), None);
    let heard = feed_at(&mut c, &mut ports, USB, b"M114\r\n", 100);
    assert!(heard.contains("ok"), "{heard:?}");
    assert_eq!(ports.holder(), Some(USB));
    // A half-typed line on USB, then silence; the UART takes over and its command is answered
    // on its own (the USB's partial line is not glued to it).
    feed_at(&mut c, &mut ports, USB, b"M1", 200);
    let heard = feed_at(&mut c, &mut ports, UART, b"M114\n", 200 + HANDOVER_MS);
    assert!(heard.contains("ok"), "{heard:?}");
    assert!(!heard.contains("error:"), "{heard:?}");
    assert_eq!(ports.holder(), Some(UART));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2_000, ..ProptestConfig::default() })]

    /// Noise never takes the session, and the next valid command on the other port still does.
    #[test]
    fn noise_never_takes_the_session(chunks in proptest::collection::vec(noise(), 1..6)) {
        let mut ports = Ports::<2>::new();
        for (k, chunk) in chunks.iter().enumerate() {
            let fed = receive(&mut ports, UART, chunk, k as u32);
            prop_assert_eq!(fed, Fed::default());
        }
        prop_assert_eq!(ports.holder(), None);
        let fed = receive(&mut ports, USB, b"M115\n", 100);
        prop_assert_eq!(fed.handovers, [USB]);
        // The noisy port cannot take it from a talking holder either.
        let mut valid = chunks.concat();
        valid.extend_from_slice(b"\nM114\n");
        prop_assert_eq!(receive(&mut ports, UART, &valid, 101), Fed::default());
        prop_assert_eq!(ports.holder(), Some(USB));
    }
}

#[test]
fn a_device_message_type_is_not_what_a_port_takes() {
    // A frame in the device's direction (what a loopback would echo) is not a host message.
    let mut buf = [0u8; proto::MAX_FRAME];
    let n = proto::encode(&DeviceMessage::Ack { seq: 3 }, &mut buf).unwrap();
    let mut ports = Ports::<2>::new();
    let fed = receive(&mut ports, UART, &buf[..n], 0);
    assert_eq!(fed.handovers, Vec::<usize>::new(), "{fed:?}");
}
