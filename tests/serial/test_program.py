"""A stored program through firmware-sim's console, as a person would use it for a classroom
demo: upload it line by line, store it, power-cycle the simulator (--storage keeps the flash),
run it, stop it, and press the button (SIGUSR1 in the simulator).

The program is assets/programs/square.json, turned into M800/M801 lines here; its CRC is worked
out here too (reachlab_link.program_crc mirrors ik-core's encoding), so the device's CRC is
checked against an independent one.
"""

import json
import os
import signal
import tempfile
import time
import unittest

import reachlab_link as link
from chip import is_chip
from sim import ROOT, Sim, parse_m114


def cdeg(value):
    return int(round(value * 100))


def square():
    """The square program as M800/M801 lines, and its body's pieces for the CRC."""
    with open(os.path.join(ROOT, "assets", "programs", "square.json")) as f:
        program = json.load(f)
    given = program.get("limits", {})
    limits = [cdeg(given.get("speed_dps", 90)), cdeg(given.get("accel_dps2", 180)),
              cdeg(given.get("line_speed_cm_s", 5)), cdeg(given.get("line_accel_cm_s2", 20))]
    lines = ['M800 N%d F%g A%g V%g C%g "%s"' % (
        len(program["waypoints"]), limits[0] / 100, limits[1] / 100, limits[2] / 100,
        limits[3] / 100, program["name"])]
    waypoints = []
    for i, w in enumerate(program["waypoints"]):
        tip = w["tip"]
        stored = {"tip": [cdeg(tip["x_cm"]), cdeg(tip["y_cm"]), cdeg(tip["z_cm"])],
                  "line": w.get("move") == "line", "dwell_ms": int(w.get("dwell_s", 0) * 1000)}
        line = "M801 I%d X%g Y%g Z%g" % (i, tip["x_cm"], tip["y_cm"], tip["z_cm"])
        if tip.get("pitch_deg", "auto") != "auto":
            stored["pitch"] = cdeg(tip["pitch_deg"])
            line += " P%g" % tip["pitch_deg"]
        if "gripper_deg" in w:
            stored["grip"] = cdeg(w["gripper_deg"])
            line += " G%g" % w["gripper_deg"]
        line += " L%d T%d" % (stored["line"], stored["dwell_ms"])
        lines.append(line)
        waypoints.append(stored)
    return program["name"], limits, waypoints, lines


@unittest.skipIf(is_chip(), "the power cycle needs firmware-sim's --storage")
class StoredProgram(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        self.flash = os.path.join(self.dir.name, "flash.bin")
        self.sim = None

    def tearDown(self):
        if self.sim:
            self.sim.close()
        self.dir.cleanup()

    def power_up(self):
        if self.sim:
            self.assertEqual(self.sim.close(), 0)
        self.sim = Sim(args=["--storage", self.flash, "--no-banner"])
        return self.sim

    def report(self):
        return parse_m114(self.sim.command("M114"))

    def test_upload_store_power_cycle_run_stop(self):
        name, limits, waypoints, lines = square()
        crc = link.program_crc(name, limits, waypoints)
        sim = self.power_up()
        self.assertEqual(sim.command("M803"), ["program: none (no stored program)", "ok"])
        sim.wait_text_idle()
        for line in lines:
            self.assertEqual(sim.command(line), ["ok"], line)
        stored = 'program:"%s" waypoints:%d crc:%08x stored' % (name, len(waypoints), crc)
        self.assertEqual(sim.command("M802 C%08x" % crc), [stored, "ok"])
        self.assertTrue(os.path.exists(self.flash + ".program"))

        # A bad upload afterwards (a wrong CRC, an unreachable waypoint) leaves it stored.
        for line in lines:
            sim.command(line)
        reply = sim.command("M802 C%08x" % (crc ^ 1))
        self.assertEqual(len(reply), 1)
        self.assertTrue(reply[0].startswith("error: the program's CRC does not match"), reply)
        self.assertEqual(sim.command("M800 N1"), ["ok"])
        self.assertEqual(sim.command("M801 I0 X90 Y0 Z5"), ["ok"])
        reply = sim.command("M802")
        self.assertTrue(reply[0].startswith("error: the program cannot run: waypoint 1"), reply)
        self.assertEqual(sim.command("M803")[0], stored)

        # Power cycle: the program is there, and nothing runs by itself.
        sim = self.power_up()
        self.assertEqual(sim.command("M803"), [stored, "ok"])
        idle = parse_m114(sim.wait_text_idle())
        time.sleep(1.0)
        again = self.report()
        self.assertEqual((again["state"], again["joints"]), ("idle", idle["joints"]))
        self.assertFalse(again["flags"] & link.FLAG_PROGRAM)

        # Run: the arm moves, flagged; a move is refused meanwhile.
        self.assertEqual(sim.command("M804"), ["ok"])
        time.sleep(1.0)
        running = self.report()
        self.assertEqual(running["state"], "moving")
        self.assertTrue(running["flags"] & link.FLAG_PROGRAM, running)
        self.assertNotEqual(running["joints"], idle["joints"])
        self.assertTrue(sim.command("G28")[0].startswith("error: a program is running"))
        self.assertEqual(sim.command("M803")[0], stored.replace("stored", "running"))

        # Stop: it halts at once and stays; attach resumes nothing.
        self.assertEqual(sim.command("M0"), ["ok"])
        halted = self.report()
        time.sleep(0.5)
        later = self.report()
        self.assertEqual((later["state"], later["joints"]), ("stopped", halted["joints"]))
        self.assertFalse(later["flags"] & link.FLAG_PROGRAM)
        self.assertEqual(sim.command("M17"), ["ok"])
        time.sleep(0.5)
        self.assertEqual(self.report()["joints"], halted["joints"])
        self.assertEqual(self.report()["state"], "idle")

    def test_the_button_runs_and_stops_it(self):
        name, limits, waypoints, lines = square()
        sim = self.power_up()
        sim.wait_text_idle()
        os.kill(sim.proc.pid, signal.SIGUSR1)
        self.assertEqual(sim.quiet(quiet_s=0.3),
                         ["error: button: no program is stored; upload one (M800, M801, M802)"])
        for line in lines:
            self.assertEqual(sim.command(line), ["ok"], line)
        self.assertEqual(sim.command("M802")[-1], "ok")
        os.kill(sim.proc.pid, signal.SIGUSR1)
        self.assertEqual(sim.quiet(quiet_s=0.3),
                         ["button: program running; M0 or the button stops it"])
        time.sleep(0.5)
        self.assertEqual(self.report()["state"], "moving")
        os.kill(sim.proc.pid, signal.SIGUSR1)
        self.assertEqual(sim.quiet(quiet_s=0.3),
                         ["button: program stopped; M17 or G28 to go on"])
        halted = self.report()
        time.sleep(0.5)
        self.assertEqual(self.report()["joints"], halted["joints"])
        self.assertEqual(halted["state"], "stopped")

    def test_a_binary_upload_is_refused_for_its_reason(self):
        sim = self.power_up()
        sim.wait_text_idle()
        # A waypoint before any begin, then a store: each nacked with its reason.
        # ProgramWaypoint: seq 7, index 0, Joints (tag 1) all 0, joint move, no dwell.
        waypoint = bytes([link.PROGRAM_WAYPOINT]) + link.varint(7) + bytes([0, 1]) + bytes(8)
        sim.send(link.frame(waypoint))
        sim.send(link.frame(bytes([link.GET_PROGRAM]) + link.varint(8)))
        _, found = sim.wait_for(lambda m: m["type"] == "Nack" and m["seq"] == 7)
        self.assertEqual(found["reason"], "upload_not_begun")
        _, info = sim.wait_for(lambda m: m["type"] == "Program")
        self.assertEqual((info["waypoints"], info["crc"], info["running"]), (0, 0, False))
