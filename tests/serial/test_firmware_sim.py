"""firmware-sim driven over its pseudo-terminal with pyserial, as a person's serial monitor and
the page would drive the chip.

Run from the repository root:

    python3 -m pip install -r tests/serial/requirements.txt
    python3 -m unittest discover -s tests/serial -v

It builds firmware-sim with cargo (respecting CARGO_TARGET_DIR), or uses the binary named by
FIRMWARE_SIM. Each test class gets a fresh simulator. With REACHLAB_DEVICE=chip (`cargo xtask test
chip`) the same tests run against the real ESP32-C3 image in an emulator (chip.py).
"""

import collections
import random
import statistics
import time
import unittest

import reachlab_link as link
import text_oracle
from chip import device, is_chip
from sim import Sim, parse_m114


def mutated_lines(rng, n):
    """Valid commands with one or two characters replaced, inserted or deleted: lines near the
    grammar, some still valid, most not."""
    valid = ["G1 B10", "J S45 T300", "G28", "M114", "M115", "G0 X10 Y0 Z30", "M251 T500",
             "G1 B-5 F60", "j e10 w-10", "M17", "M503", "?", "help"]
    alphabet = "GMJgmjBSEWRGTFXYZP0123456789.-+ ;?"
    out = []
    for _ in range(n):
        s = list(rng.choice(valid))
        for _ in range(rng.randint(1, 2)):
            op, i = rng.randrange(3), rng.randrange(len(s) + 1)
            if op == 0 and s:
                s[min(i, len(s) - 1)] = rng.choice(alphabet)
            elif op == 1:
                s.insert(i, rng.choice(alphabet))
            elif s:
                del s[min(i, len(s) - 1)]
        out.append("".join(s))
    return out


class PinnedBytes(unittest.TestCase):
    """The Python encoder agrees with bytes pinned in ik-core/src/proto/tests.rs."""

    def test_frames_match_the_rust_pins(self):
        self.assertEqual(link.heartbeat(7).hex(" "), "00 08 03 06 07 6e 55 39 35 00")
        self.assertEqual(
            link.set_joints(1, [0, 9000, -4500, 0, 0, 9000]).hex(" "),
            "00 04 03 01 01 06 d0 8c 01 a7 46 01 04 d0 8c 01 05 f0 80 19 32 00")
        self.assertEqual(
            link.set_joints(300, [-9000, 18000, 9000, -9000, 9000, 0], 1500).hex(" "),
            "00 14 03 01 ac 02 cf 8c 01 a0 99 02 d0 8c 01 cf 8c 01 d0 8c 01 08 01 dc 0b 96"
            " e8 ca b0 00")
        self.assertEqual(link.simple(link.HOME, 4).hex(" "), "00 08 03 03 04 91 f0 47 d1 00")
        self.assertEqual(link.hello().hex(" "), "00 02 03 06 03 f1 36 0e 64 00")
        self.assertEqual(link.simple(link.STORE_CONFIG, 13).hex(" "),
                         "00 08 03 0b 0d 3d c2 42 60 00")
        self.assertEqual(link.simple(link.LOAD_CONFIG, 14).hex(" "),
                         "00 08 03 0c 0e 40 05 0a b6 00")
        hello = bytes.fromhex(
            "00 02 03 02 02 02 01 01 14 cc 08 b0 09 b0 09 e2 09 32 aa ea a1 db 03 01 16 6b 88 19"
            " 00")
        self.assertEqual(list(link.StreamDecoder().feed(hello)), [("message", {
            "type": "Hello", "protocol": 2, "firmware": (0, 1, 0), "chip": "esp32c3",
            "geometry": [1100, 1200, 1200, 1250], "tick_hz": 50, "build": "3b68752a-dirty"})])
        status = bytes.fromhex(
            "00 06 03 03 01 02 08 06 d0 8c 01 a7 46 01 15 d0 8c 01 dc 0b dc 0b e8 07 dc 0b dc 0b"
            " dc 0b 02 65 20 7d a3 00")
        events = list(link.StreamDecoder().feed(status))
        self.assertEqual(events, [("message", {
            "type": "Status", "seq": 1, "state": "moving", "flags": 8,
            "joints": [0, 9000, -4500, 0, 0, 9000],
            "pulses_us": [1500, 1500, 1000, 1500, 1500, 1500], "rx_errors": 2})])


class TextCommands(unittest.TestCase):
    """A person at a serial monitor."""

    @classmethod
    def setUpClass(cls):
        cls.sim = device()
        cls.sim.wait_text_idle()

    @classmethod
    def tearDownClass(cls):
        rc = cls.sim.close()
        assert rc == 0, "firmware-sim exit status %d" % rc

    def test_m114_reports_home(self):
        report = self.sim.command("M114")
        self.assertEqual(len(report), 3, report)
        self.assertTrue(report[0].startswith("X:0.00 Y:0.00 Z:47.50 P:90.00 B:0.00 S:90.00"),
                        report)
        self.assertIn("state:idle", report[0])
        self.assertTrue(report[1].startswith("pulses_us:1500 1500 1500 1500 1500 1500"),
                        report)
        self.assertEqual(report[2], "ok")

    def test_g0_moves_the_tip_by_ik(self):
        self.assertEqual(self.sim.command("G0 X10 Y0 Z30"), ["ok"])
        report = self.sim.wait_text_idle()
        self.assertTrue(report[0].startswith("X:10.00 Y:0.00 Z:30.00"), report)
        self.assertEqual(self.sim.command("g28"), ["ok"])
        self.sim.wait_text_idle()

    def test_joint_move_and_limits(self):
        self.assertEqual(self.sim.command("G1 B20 T200"), ["ok"])
        report = self.sim.wait_text_idle()
        self.assertIn("B:20.00", report[0])
        self.assertEqual(
            self.sim.command("J B95"),
            ["error: base target is outside its limits (-90.00 to 90.00 deg)"])
        self.assertEqual(self.sim.command("G28"), ["ok"])
        self.sim.wait_text_idle()

    def test_garbage_gets_error_never_silence(self):
        """Random and mutated lines: each gets exactly the answer text_oracle predicts, nothing
        is left unread, a refused line moves nothing, and the console still serves afterwards."""
        sim = self.sim
        rng = random.Random(4)
        cases = ["blah", "G0 X", "G0 X1 X2", "M999", "G0 Y1e9", "  ;;; ", "\x7f\x7f", ""]
        cases += ["".join(chr(rng.randrange(0x21, 0x7F)) for _ in range(rng.randrange(1, 40)))
                  for _ in range(30)]
        cases += mutated_lines(random.Random(8), 60)
        counts = collections.Counter()
        for line in cases:
            expect = text_oracle.outcome(line)
            counts[expect[0]] += 1
            before = sim.report()
            self.assertEqual(before["state"], "idle", before)
            what = "%r (expected %s)" % (line, expect)
            if expect[0] == "silent":
                sim.port.write(line.encode() + b"\r\n")
                self.assertEqual(sim.quiet(), [], what)
            else:
                reply = sim.command(line)
                self.assertEqual(sim.quiet(), [], "%s: more after %r" % (what, reply))
                if expect[0] == "error":
                    self.assertEqual(len(reply), 1, "%s -> %r" % (what, reply))
                    self.assertTrue(reply[0].startswith("error: "), "%s -> %r" % (what, reply))
                elif expect[0] == "help":
                    self.assertEqual(reply[-1], "ok", what)
                    self.assertEqual(reply[:-1], self.help_lines(), what)
                elif expect[0] == "ok":
                    lines = expect[2].get("lines", 0)
                    self.assertEqual(len(reply), lines + 1, "%s -> %r" % (what, reply))
                    self.assertEqual(reply[-1], "ok", "%s -> %r" % (what, reply))
                else:  # "device": ok, or one refusal
                    self.assertTrue(reply == ["ok"] or (len(reply) == 1 and reply[0].startswith(
                        "error: ")), "%s -> %r" % (what, reply))
                    if reply != ["ok"]:
                        expect = ("error", reply[0])
            if expect[0] in ("silent", "error", "help"):
                after = sim.report()
                for key in ("joints", "pulses_us", "state"):
                    self.assertEqual(after[key], before[key], "%s moved the arm" % what)
            else:
                self.restore(expect)
        # Every kind of outcome was exercised.
        self.assertGreaterEqual(counts["error"], 60, counts)
        self.assertGreaterEqual(counts["ok"], 8, counts)
        self.assertGreaterEqual(counts["silent"], 2, counts)
        # Non-ASCII bytes and an overlong line.
        sim.port.write(b"\xff\xfe\xc3\xa9\r\n")
        reply = sim.wait_reply("non-ASCII bytes")
        self.assertEqual(len(reply), 1, reply)
        self.assertTrue(reply[0].startswith("error: "), reply)
        self.assertEqual(sim.quiet(), [])
        self.assertEqual(sim.command("x" * 200), ["error: line longer than 96 characters"])
        self.assertEqual(sim.quiet(), [])
        # Still served: a report, and a move that happens.
        self.assertEqual(sim.report()["joints"], text_oracle.HOME)
        self.assertEqual(sim.command("G1 B10 T200"), ["ok"])
        self.assertIn("B:10.00", sim.wait_text_idle()[0])
        self.assertEqual(sim.command("G28"), ["ok"])
        self.assertEqual(sim.wait_text_idle()[0].split(" state")[0],
                         "X:0.00 Y:0.00 Z:47.50 P:90.00 B:0.00 S:90.00 E:0.00 W:0.00 R:0.00 "
                         "G:90.00")
        print("\n  %d lines: %s" % (len(cases), dict(counts)))

    def help_lines(self):
        if not hasattr(self, "_help"):
            TextCommands._help = self.sim.command("help")[:-1]
        return self._help

    def restore(self, expect):
        """After an accepted line: check what it did, then back to home, idle, factory config."""
        sim = self.sim
        name = expect[1]
        if name == "move_joints":
            report = parse_m114(sim.wait_text_idle(timeout=15))
            for got, want in zip(report["joints"], expect[2]["joints"]):
                self.assertAlmostEqual(got, want, delta=0.006, msg=(report, expect))
        if name in ("set_watchdog", "set_joint", "factory"):
            self.assertEqual(sim.command("M502"), ["ok"])
        if name in ("stop", "estop", "detach", "attach", "move_joints", "move_to", "home",
                    "set_joint", "factory"):
            self.assertEqual(sim.command("G28"), ["ok"])
        report = parse_m114(sim.wait_text_idle(timeout=15))
        self.assertEqual(report["joints"], text_oracle.HOME, report)
        self.assertEqual(sim.quiet(), [])

    def test_help(self):
        reply = self.sim.command("help")
        self.assertGreater(len(reply), 5)
        self.assertTrue(reply[0].startswith("G0 "))
        self.assertEqual(reply[-1], "ok")


class BinaryFrames(unittest.TestCase):
    """The page's side: frames, acks and the status stream."""

    @classmethod
    def setUpClass(cls):
        cls.sim = device()
        cls.sim.port.reset_input_buffer()
        cls.sim.send(link.hello())
        _, cls.hello = cls.sim.wait_for(lambda m: m["type"] == "Hello")
        cls.sim.wait_for(lambda m: m["type"] == "Status" and m["state"] == "idle",
                         timeout=5, heartbeat_seq=0)

    @classmethod
    def tearDownClass(cls):
        rc = cls.sim.close()
        assert rc == 0, "firmware-sim exit status %d" % rc

    def test_hello(self):
        h = self.hello
        chip = "esp32c3" if is_chip() else "simulator"
        self.assertEqual((h["protocol"], h["chip"], h["tick_hz"]), (link.VERSION, chip, 50))
        self.assertEqual(h["geometry"], [1100, 1200, 1200, 1250])

    def test_set_joints_is_acked_and_the_status_shows_the_motion(self):
        sim = self.sim
        sim.send(link.simple(link.HOME, 10))
        sim.wait_for(lambda m: m["type"] == "Status" and m["seq"] == 10
                     and m["state"] == "idle", timeout=5)
        sim.messages.clear()
        sim.send(link.set_joints(11, [3000, 9000, 0, 0, 0, 9000]))
        sim.wait_for(lambda m: m["type"] == "Ack" and m["seq"] == 11)
        sim.wait_for(lambda m: m["type"] == "Status" and m["joints"][0] == 3000
                     and m["state"] == "idle", heartbeat_seq=12)
        bases = [s["joints"][0] for s in sim.statuses() if s["seq"] >= 11]
        steps = [b - a for a, b in zip(bases, bases[1:])]
        self.assertTrue(all(0 <= s <= 181 for s in steps), steps)  # ≤ 1.8° per 20 ms tick
        self.assertGreaterEqual(len([s for s in steps if s > 0]), 16, "30° takes 17 ticks")
        final = sim.statuses()[-1]
        # 1500 µs + 30° × 11.111 µs/°
        self.assertEqual(final["pulses_us"][0], 1833)
        # And back.
        sim.send(link.set_joints(13, [0, 9000, 0, 0, 0, 9000], 500))
        sim.wait_for(lambda m: m["type"] == "Status" and m["seq"] == 13
                     and m["joints"][0] == 0 and m["state"] == "idle", heartbeat_seq=14)

    def test_out_of_limit_is_nacked(self):
        sim = self.sim
        sim.messages.clear()
        sim.send(link.set_joints(21, [9500, 9000, 0, 0, 0, 9000]))
        _, nack = sim.wait_for(lambda m: m["type"] == "Nack" and m["seq"] == 21)
        self.assertEqual((nack["reason"], nack["joint"]), ("joint_limit", 0))

    def test_silence_in_a_stream_makes_the_watchdog_hold(self):
        """A host streams a set-joints and goes silent: after the watchdog's 500 ms (the factory
        setting) the arm holds where it is, flagged, until the next valid frame."""
        sim = self.sim
        sim.run(0.2, heartbeat_seq=40)
        sim.messages.clear()
        # Streamed (no duration): the watchdog arms. A far target, so it is still on the way.
        sim.send(link.set_joints(41, [6000, 4000, -6000, 3000, 0, 9000]))
        t_ack, _ = sim.wait_for(lambda m: m["type"] == "Ack" and m["seq"] == 41)
        t_held, held = sim.wait_for(
            lambda m: m["type"] == "Status" and m["state"] == "holding", timeout=3)
        self.assertTrue(held["flags"] & 0x04, held)
        self.assertGreaterEqual(t_held - t_ack, 0.4, "held before the watchdog's time")
        sim.run(0.4)
        later = [m for t, m in sim.of("Status") if t > t_held]
        self.assertGreater(len(later), 5, "statuses keep streaming while it holds")
        for s in later:
            self.assertEqual((s["state"], s["joints"]), ("holding", held["joints"]))
        # The next valid frame clears the trip.
        sim.messages.clear()
        sim.send(link.heartbeat(42))
        sim.wait_for(lambda m: m["type"] == "Ack" and m["seq"] == 42)
        sim.wait_for(lambda m: m["type"] == "Status" and not m["flags"] & 0x04,
                     heartbeat_seq=43)

    def test_a_corrupted_frame_moves_nothing(self):
        sim = self.sim
        sim.run(0.2, heartbeat_seq=30)
        before = sim.statuses()[-1]
        self.assertEqual(before["state"], "idle")
        sim.messages.clear()
        rng = random.Random(7)
        good = link.set_joints(31, [4500, 4500, 4500, 4500, 4500, 4500])
        sent = 0
        for _ in range(200):
            bad = bytearray(good)
            for _ in range(rng.randrange(1, 5)):
                bad[rng.randrange(len(bad))] ^= 1 << rng.randrange(8)
            if bytes(bad) == good:
                continue
            sim.send(bytes(bad))
            sent += 1
        # Cut short, too.
        sim.send(good[:-3])
        sim.send(good[:5])
        sim.run(0.6, heartbeat_seq=32)
        acks = [m["seq"] for _, m in sim.of("Ack")]
        self.assertNotIn(31, acks)
        after = sim.statuses()
        self.assertTrue(after, "status keeps streaming")
        for s in after:
            self.assertEqual(s["joints"], before["joints"])
            self.assertEqual(s["pulses_us"], before["pulses_us"])
        self.assertGreater(after[-1]["rx_errors"], before["rx_errors"])
        print("\n  corrupted frames sent: %d, accepted: 0, rx_errors %d -> %d"
              % (sent + 2, before["rx_errors"], after[-1]["rx_errors"]))
        # The link still works.
        sim.send(link.heartbeat(33))
        sim.wait_for(lambda m: m["type"] == "Ack" and m["seq"] == 33)

    def test_latency_and_link_budget(self):
        """Streams set-joints at ~50 Hz; measures write -> status showing the target's pulse."""
        sim = self.sim
        sim.messages.clear()
        sent = {}
        sizes = []
        t_end = time.monotonic() + 3.0
        next_send = time.monotonic()
        angle = 0
        seq = 59  # the first frame, 60, starts a rising half (60 // 30 is even)
        while time.monotonic() < t_end:
            now = time.monotonic()
            if now >= next_send:
                seq += 1
                # A triangle wave, 0.5° a frame: even three frames in one tick stay within
                # one tick's slew (1.8°), so each target's pulse is out on the next tick.
                phase = (seq // 30) % 2
                angle += 50 if phase == 0 else -50
                f = link.set_joints(seq, [angle, 9000, 0, 0, 0, 9000])
                sizes.append(len(f))
                sent[seq] = (time.monotonic(), angle)
                sim.send(f)
                # 49.3 Hz: the page's clock is not the device's, so the phase slides through
                # the whole 20 ms tick and the figures cover every arrival time. After a stall
                # (a loaded machine) start afresh rather than send a catch-up burst, which could
                # move a target further in one tick than the slew allows.
                next_send = max(next_send + 0.0203, time.monotonic() + 0.005)
            sim.pump()
        sim.run(0.1)
        # For every frame: the first status that carries its target, or a newer one (two frames
        # can land in one tick), at that target, with the pulse the target maps to. On a loaded
        # machine several frames can land in one tick and together ask for more than one tick's
        # slew; the arm then reaches the newest target a tick later, so the first status at its
        # target is the one that counts (timing is reported, not asserted).
        statuses = [(t, m) for t, m in sim.of("Status") if m["seq"] in sent]
        latencies = []
        for s, (t0, _) in sent.items():
            for t, m in statuses:
                if m["seq"] >= s and m["joints"][0] == sent[m["seq"]][1]:
                    a = sent[m["seq"]][1]
                    expect_us = round(1500 + a / 100 * 2000 / 180)
                    self.assertLessEqual(abs(m["pulses_us"][0] - expect_us), 1, m)
                    latencies.append((t - t0) * 1000)
                    break
        self.assertGreater(len(latencies), 0.95 * len(sent), (len(latencies), len(sent)))
        latencies.sort()
        p50 = statistics.median(latencies)
        p95 = latencies[int(0.95 * (len(latencies) - 1))]
        mean = statistics.mean(sizes)
        print("\n  set-joints frames: %d sent, %.1f B mean (%d-%d B), %.1f%% of 11520 B/s at 50 Hz"
              % (len(sizes), mean, min(sizes), max(sizes), mean * 50 / 11520 * 100))
        print("  target -> pulse latency (write to status with the new pulse): "
              "p50 %.1f ms, p95 %.1f ms, max %.1f ms over %d frames"
              % (p50, p95, latencies[-1], len(latencies)))
        # Timing is reported, not asserted: this machine is shared, and a test that fails when
        # it is busy says nothing about the firmware. The figure to compare with is one 20 ms
        # servo period.


@unittest.skipIf(is_chip(), "firmware-sim's own process (stdin, SIGTERM); the chip has neither")
class Lifecycle(unittest.TestCase):
    def test_exits_when_stdin_closes(self):
        sim = Sim()
        t0 = time.monotonic()
        self.assertEqual(sim.close(), 0)
        # A hang detector, not a timing test: closing stdin must end it, however busy the machine.
        self.assertLess(time.monotonic() - t0, 20.0)

    def test_exits_on_sigterm(self):
        sim = Sim()
        sim.proc.terminate()
        self.assertEqual(sim.proc.wait(timeout=5), 0)
        sim.port.close()
        sim.proc.stdin.close()
        sim.proc.stdout.close()
        sim.proc.stderr.close()


if __name__ == "__main__":
    unittest.main()
