"""firmware-sim driven over its pseudo-terminal with pyserial, as a person's serial monitor and
the page would drive the chip.

Run from the repository root:

    python3 -m pip install -r tests/serial/requirements.txt
    python3 -m unittest discover -s tests/serial -v

It builds firmware-sim with cargo (respecting CARGO_TARGET_DIR), or uses the binary named by
FIRMWARE_SIM. Each test class gets a fresh simulator.
"""

import os
import random
import statistics
import subprocess
import time
import unittest

import serial

import reachlab_link as link

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

_binary = None


def sim_binary():
    global _binary
    if _binary:
        return _binary
    if os.environ.get("FIRMWARE_SIM"):
        _binary = os.environ["FIRMWARE_SIM"]
        return _binary
    subprocess.run(
        ["cargo", "build", "--quiet", "-p", "firmware", "--features", "sim",
         "--bin", "firmware-sim"],
        cwd=ROOT, check=True)
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
    _binary = os.path.join(target, "debug", "firmware-sim")
    return _binary


class Sim:
    """One firmware-sim process and a pyserial port on its pty."""

    def __init__(self):
        # stdin is a pipe: closing it (or this process dying) stops the simulator.
        self.proc = subprocess.Popen(
            [sim_binary()], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
            stderr=subprocess.PIPE)
        first = self.proc.stdout.readline().decode()
        if not first.startswith("PTY "):
            raise RuntimeError("firmware-sim said %r" % first)
        self.path = first.split(" ", 1)[1].strip()
        self.port = serial.Serial(self.path, 115200, timeout=0.002)
        self.decoder = link.StreamDecoder()
        self.lines, self.messages, self.errors = [], [], []

    def close(self):
        self.port.close()
        self.proc.stdin.close()
        rc = self.proc.wait(timeout=5)
        self.proc.stderr.close()
        self.proc.stdout.close()
        return rc

    def pump(self):
        """Reads whatever arrived; returns the number of events."""
        # Wait briefly for one byte, then take everything already there: a plain read(4096)
        # would sit out the whole timeout and make every timestamp late.
        data = self.port.read(1)
        if data:
            data += self.port.read(self.port.in_waiting)
        n = 0
        for kind, value in self.decoder.feed(data):
            n += 1
            {"line": self.lines, "message": self.messages, "error": self.errors}[kind].append(
                (time.monotonic(), value))
        return n

    # ---- text ----

    def command(self, line, timeout=2.0):
        """Sends one text line; returns the reply lines up to and including ok / error:."""
        self.pump()
        self.lines.clear()
        self.port.write(line.encode() + b"\r\n")
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.pump()
            replies = [v for _, v in self.lines]
            if replies and (replies[-1] == "ok" or replies[-1].startswith("error:")):
                return replies
        raise AssertionError("no reply to %r (got %r)" % (line, [v for _, v in self.lines]))

    def wait_text_idle(self, timeout=5.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            report = self.command("M114")
            if "state:idle" in report[0]:
                return report
            time.sleep(0.1)
        raise AssertionError("never idle")

    # ---- binary ----

    def send(self, frame):
        self.port.write(frame)

    def run(self, seconds, heartbeat_seq=None):
        """Reads for `seconds`, feeding the watchdog every 100 ms when given a seq to use."""
        end = time.monotonic() + seconds
        next_beat = 0.0
        while time.monotonic() < end:
            if heartbeat_seq is not None and time.monotonic() >= next_beat:
                self.send(link.heartbeat(heartbeat_seq))
                next_beat = time.monotonic() + 0.1
            self.pump()

    def of(self, kind):
        return [(t, m) for t, m in self.messages if m["type"] == kind]

    def statuses(self):
        return [m for _, m in self.of("Status")]

    def wait_for(self, predicate, timeout=3.0, heartbeat_seq=None):
        end = time.monotonic() + timeout
        next_beat = 0.0
        while time.monotonic() < end:
            if heartbeat_seq is not None and time.monotonic() >= next_beat:
                self.send(link.heartbeat(heartbeat_seq))
                next_beat = time.monotonic() + 0.1
            self.pump()
            for t, m in self.messages:
                if predicate(m):
                    return t, m
        raise AssertionError("timed out; last messages %r" % [m for _, m in self.messages[-3:]])


class PinnedBytes(unittest.TestCase):
    """The Python encoder agrees with bytes pinned in ik-core/src/proto/tests.rs."""

    def test_frames_match_the_rust_pins(self):
        self.assertEqual(link.heartbeat(7).hex(" "), "00 04 01 06 07 04 81 bd 36 00")
        self.assertEqual(
            link.set_joints(1, [0, 9000, -4500, 0, 0, 9000]).hex(" "),
            "00 04 01 01 01 06 d0 8c 01 a7 46 01 04 d0 8c 01 05 61 31 9f 9a 00")
        self.assertEqual(
            link.set_joints(300, [-9000, 18000, 9000, -9000, 9000, 0], 1500).hex(" "),
            "00 14 01 01 ac 02 cf 8c 01 a0 99 02 d0 8c 01 cf 8c 01 d0 8c 01 08 01 dc 0b 7f 3b"
            " 5c 5d 00")
        self.assertEqual(link.simple(link.HOME, 4).hex(" "), "00 08 01 03 04 ff 24 c3 d2 00")
        self.assertEqual(link.hello().hex(" "), "00 02 01 06 01 b3 83 84 89 00")
        status = bytes.fromhex(
            "00 06 01 03 01 02 08 06 d0 8c 01 a7 46 01 15 d0 8c 01 dc 0b dc 0b e8 07 dc 0b dc"
            " 0b dc 0b 02 2d 92 72 65 00")
        events = list(link.StreamDecoder().feed(status))
        self.assertEqual(events, [("message", {
            "type": "Status", "seq": 1, "state": "moving", "flags": 8,
            "joints": [0, 9000, -4500, 0, 0, 9000],
            "pulses_us": [1500, 1500, 1000, 1500, 1500, 1500], "rx_errors": 2})])


class TextCommands(unittest.TestCase):
    """A person at a serial monitor."""

    @classmethod
    def setUpClass(cls):
        cls.sim = Sim()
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
        rng = random.Random(4)
        cases = ["blah", "G0 X", "G0 X1 X2", "M999", "G0 Y1e9", "  ;;; ", "\x7f\x7f"]
        cases += ["".join(chr(rng.randrange(0x21, 0x7F)) for _ in range(rng.randrange(1, 40)))
                  for _ in range(30)]
        for line in cases:
            if line.strip().startswith(";"):
                continue
            reply = self.sim.command(line)
            self.assertTrue(reply[-1].startswith("error:") or reply[-1] == "ok",
                            "%r -> %r" % (line, reply))
        # Non-ASCII bytes and an overlong line.
        self.sim.lines.clear()
        self.sim.port.write(b"\xff\xfe\xc3\xa9\r\n")
        self.assertEqual(self.sim.command("x" * 200),
                         ["error: line longer than 96 characters"])
        self.assertEqual(self.sim.command("M114")[-1], "ok", "still answering")

    def test_help(self):
        reply = self.sim.command("help")
        self.assertGreater(len(reply), 5)
        self.assertTrue(reply[0].startswith("G0 "))
        self.assertEqual(reply[-1], "ok")


class BinaryFrames(unittest.TestCase):
    """The page's side: frames, acks and the status stream."""

    @classmethod
    def setUpClass(cls):
        cls.sim = Sim()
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
        self.assertEqual((h["protocol"], h["chip"], h["tick_hz"]), (1, "simulator", 50))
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
        # For every frame: the first status carrying its target, or a newer one (two frames
        # can land in one tick), with the pulse that target maps to.
        statuses = [(t, m) for t, m in sim.of("Status") if m["seq"] in sent]
        latencies = []
        for s, (t0, _) in sent.items():
            for t, m in statuses:
                if m["seq"] >= s:
                    a = sent[m["seq"]][1]
                    expect_us = round(1500 + a / 100 * 2000 / 180)
                    self.assertEqual(m["joints"][0], a)
                    self.assertLessEqual(abs(m["pulses_us"][0] - expect_us), 1)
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
