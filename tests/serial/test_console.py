"""The text console against hostile input (issue 8): stray 0x00 bytes and line noise must not
deafen it, and numbers outside sane bounds are refused with the real reason, moving nothing.

Run from the repository root with the other serial tests:

    python3 -m unittest discover -s tests/serial -v
"""

import random
import time
import unittest

import reachlab_link as link
from chip import device
from sim import parse_m114

# A person is answered within this long of pressing Enter (issue 8: "within a second").
ANSWER_S = 1.0
# The firmware drops an unfinished frame after 250 ms without a byte; wait longer than that.
SILENCE_S = 0.5
HOME_JOINTS = [0.0, 90.0, 0.0, 0.0, 0.0, 90.0]


def assert_same_pose(test, before, after, what):
    for key in ("joints", "pulses_us", "state"):
        test.assertEqual(after[key], before[key], "%s: %s changed" % (what, key))


class StrayBytes(unittest.TestCase):
    """Each test gets a fresh simulator: a console that goes deaf stays deaf."""

    def setUp(self):
        self.sim = device()
        self.sim.wait_text_idle(timeout=15)
        self.sim.quiet()

    def tearDown(self):
        self.assertEqual(self.sim.close(), 0, "firmware-sim exit status")

    def m114_answered(self, what):
        """Waits at most ANSWER_S for the M114 reply; returns it parsed."""
        return parse_m114(self.sim.wait_reply(what, timeout=ANSWER_S))

    def test_one_nul_then_typed_m114_is_answered(self):
        sim = self.sim
        before = sim.report()
        # Ctrl-@ in a terminal, then M114 typed at a person's pace, Enter as CR LF.
        sim.port.write(b"\x00")
        sim.type_slowly(b"M114\r\n", gap_s=0.03)
        after = self.m114_answered("M114 typed after a 0x00 byte")
        assert_same_pose(self, before, after, "a NUL and M114")
        self.assertEqual(sim.quiet(), [])
        self.assertEqual(sim.command("M115")[-1], "ok", "still answering")

    def test_nul_variants_then_line_is_answered(self):
        """Two zeros, a zero and an empty Enter, a zero in the middle of a typed line (the text
        before it is lost, the line after it is read), a bare CR: each time on a fresh device,
        the next line is answered."""
        for prefix, line in [(b"\x00\x00", b"M114\r\n"), (b"\x00\r\n", b"M114\r\n"),
                             (b"M11\x00", b"M114\n"), (b"\x00", b"m114\r")]:
            with self.subTest(prefix=prefix, line=line):
                sim = device()
                try:
                    sim.report()  # the banner, if any, is out before this reply
                    self.assertEqual(sim.quiet(), [])
                    sim.port.write(prefix)
                    sim.type_slowly(line, gap_s=0.01)
                    parse_m114(sim.wait_reply("%r after %r" % (line, prefix), timeout=ANSWER_S))
                    self.assertEqual(sim.quiet(), [])
                finally:
                    self.assertEqual(sim.close(), 0)

    def test_line_noise_then_m114_is_answered_and_counted(self):
        sim = self.sim
        noise = random.Random(5).randbytes(1024)
        self.assertGreaterEqual(noise.count(0), 2, "the noise holds zeros")
        before = sim.report()
        sim.port.write(noise)
        # The line falls silent (whatever the noise made the device say, it says at once).
        end = time.monotonic() + SILENCE_S
        while time.monotonic() < end:
            sim.pump()
        noise_replies = sim.quiet()
        sim.lines.clear()
        # Whatever the noise got back, none of it was a command carried out.
        self.assertTrue(all(r.startswith("error: ") or r.startswith("reachlab firmware")
                            for r in noise_replies), noise_replies)
        sim.port.write(b"M114\r\n")
        after = self.m114_answered("M114 after 1 KB of noise (it said %r)" % noise_replies)
        assert_same_pose(self, before, after, "1 KB of noise")
        self.assertGreater(after["rx_errors"], before["rx_errors"],
                           "the dropped noise is counted in rx_errors")
        self.assertEqual(sim.quiet(), [])

    def test_partial_frame_is_dropped_after_silence_and_counted(self):
        sim = self.sim
        before = sim.report()
        # A set-joints frame that lost its tail (and its closing zero) on the way.
        sim.port.write(link.set_joints(5, [3000, 9000, 0, 0, 0, 9000])[:12])
        end = time.monotonic() + SILENCE_S
        while time.monotonic() < end:
            sim.pump()
        # The device may tell the person what it dropped; it must not act on it.
        notices = sim.quiet()
        self.assertLessEqual(len(notices), 1, notices)
        self.assertTrue(all(n.startswith("error: ") for n in notices), notices)
        sim.lines.clear()
        sim.port.write(b"M114\r\n")
        after = self.m114_answered("M114 after a cut frame and silence")
        assert_same_pose(self, before, after, "a cut frame")
        self.assertEqual(after["rx_errors"], before["rx_errors"] + 1,
                         "the dropped frame is counted once")

    def test_frame_in_slow_chunks_is_still_a_frame(self):
        """The deadline is for silence, not for slow hosts: a frame whose chunks come 80 ms
        apart (the page's bridge has gaps like that) is still acked. An attempt in which this
        machine itself stalled a gap past 200 ms proves nothing and is tried again."""
        sim = self.sim
        for attempt in range(3):
            seq = 77 + attempt
            frame = link.heartbeat(seq)
            written = []
            for chunk in (frame[:3], frame[3:6], frame[6:]):
                sim.port.write(chunk)
                written.append(time.monotonic())
                end = time.monotonic() + 0.08
                while time.monotonic() < end:
                    sim.pump()
            gaps = [b - a for a, b in zip(written, written[1:])]
            try:
                sim.wait_for(lambda m: m["type"] == "Ack" and m["seq"] == seq, timeout=2)
                return
            except AssertionError:
                if max(gaps) < 0.2:
                    raise AssertionError("a frame sent in chunks %s ms apart was not acked"
                                         % [round(g * 1000) for g in gaps])
        self.fail("this machine stalled every attempt past 200 ms between chunks")


class Bounds(unittest.TestCase):
    """Absurd numbers are refused, nothing moves, and the console carries on."""

    @classmethod
    def setUpClass(cls):
        cls.sim = device()
        cls.sim.wait_text_idle(timeout=15)

    @classmethod
    def tearDownClass(cls):
        rc = cls.sim.close()
        assert rc == 0, "firmware-sim exit status %d" % rc

    def setUp(self):
        self.home()

    def home(self):
        """Home and idle, whatever came before (a move that should have been refused, say)."""
        self.sim.quiet()
        self.assertEqual(self.sim.command("G28"), ["ok"])
        report = parse_m114(self.sim.wait_text_idle(timeout=15))
        self.assertEqual(report["joints"], HOME_JOINTS)

    def assert_refused(self, line, contains=None):
        sim = self.sim
        before = sim.report()
        reply = sim.command(line)
        self.assertEqual(len(reply), 1, "%r -> %r" % (line, reply))
        self.assertTrue(reply[0].startswith("error: "), "%r -> %r" % (line, reply))
        if contains:
            self.assertIn(contains, reply[0], line)
        self.assertEqual(sim.quiet(), [])
        assert_same_pose(self, before, sim.report(), line)
        self.assert_still_served()
        return reply[0]

    def assert_still_served(self):
        sim = self.sim
        self.assertEqual(sim.command("G1 B1 T50"), ["ok"])
        self.assertIn("B:1.00", sim.wait_text_idle()[0])
        self.assertEqual(sim.command("G1 B0 T50"), ["ok"])
        self.assertIn("B:0.00", sim.wait_text_idle()[0])

    def assert_moves(self, line, base_deg, timeout=15):
        self.assertEqual(self.sim.command(line), ["ok"], line)
        report = parse_m114(self.sim.wait_text_idle(timeout=timeout))
        self.assertAlmostEqual(report["joints"][0], base_deg, delta=0.006, msg=line)

    def test_months_long_move_is_refused(self):
        self.assert_refused("G1 B10 F0.000001")

    def test_speed_outside_1_to_600_is_refused(self):
        for line in ["G1 B10 F0.99", "G1 B10 F0", "G1 B10 F-5", "G1 B10 F600.5", "G1 B10 F601",
                     "G1 B10 F100000", "J B10 F0.5", "G0 X10 Y0 Z30 F0.5",
                     "G0 X10 Y0 Z30 F601"]:
            with self.subTest(line=line):
                self.home()
                self.assert_refused(line)

    def test_speed_bounds_themselves_are_accepted(self):
        self.assert_moves("G1 B1 F1", 1.0)  # one degree at 1 deg/s: a second
        self.assert_moves("G1 B20 F600", 20.0)

    def test_duration_over_a_minute_is_refused(self):
        for line in ["G1 B10 T60001", "G1 B10 T65535", "G1 B10 T100000"]:
            with self.subTest(line=line):
                self.home()
                self.assert_refused(line)

    def test_duration_of_a_minute_is_accepted(self):
        sim = self.sim
        self.assertEqual(sim.command("G1 B10 T60000"), ["ok"])
        report = sim.report()
        self.assertEqual(report["state"], "moving", report)
        # A minute for 10 deg: after a tick or two it has barely left.
        self.assertLess(report["joints"][0], 1.0, report)
        self.assertEqual(sim.command("G28"), ["ok"])
        self.assertEqual(parse_m114(sim.wait_text_idle())["joints"], HOME_JOINTS)

    def test_watchdog_over_a_minute_is_refused(self):
        sim = self.sim
        config = sim.command("M503")
        self.assertIn("M251 T500 D0 ; watchdog", config)
        self.assert_refused("M251 T60001")
        self.assertEqual(sim.command("M503"), config, "configuration unchanged")

    def test_range_wider_than_a_turn_names_the_real_cause(self):
        sim = self.sim
        config = sim.command("M503")
        error = self.assert_refused("M250 J4 K1 L-200 U200", contains="360")
        self.assertNotIn("arm lengths", error)
        self.assertEqual(sim.command("M503"), config, "configuration unchanged")


if __name__ == "__main__":
    unittest.main()
