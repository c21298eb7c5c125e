"""firmware-sim for the serial tests and the soak: finding (or building) the binary, and one
simulator process with a pyserial port on its pseudo-terminal.

The binary is FIRMWARE_SIM when set; otherwise cargo builds it (respecting CARGO_TARGET_DIR).
"""

import os
import re
import subprocess
import time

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


# The two lines of an M114 report, e.g.
#   X:0.00 Y:0.00 Z:47.50 P:90.00 B:0.00 S:90.00 E:0.00 W:0.00 R:0.00 G:90.00 state:idle
#   pulses_us:1500 1500 1500 1500 1500 1500 flags:0x00 rx_errors:0
_POSITION = re.compile(
    r"^X:(\S+) Y:(\S+) Z:(\S+) P:(\S+) B:(\S+) S:(\S+) E:(\S+) W:(\S+) R:(\S+) G:(\S+)"
    r" state:(\w+)$")
_PULSES = re.compile(r"^pulses_us:((?:\d+ ){5}\d+) flags:0x([0-9a-fA-F]+) rx_errors:(\d+)$")


def parse_m114(reply):
    """An M114 reply (its lines, `ok` last) as a dict: tip, joints (deg), state, pulses, flags,
    rx_errors. Raises AssertionError when it is not one."""
    if len(reply) != 3 or reply[2] != "ok":
        raise AssertionError("not an M114 reply: %r" % (reply,))
    m, p = _POSITION.match(reply[0]), _PULSES.match(reply[1])
    if not m or not p:
        raise AssertionError("not an M114 reply: %r" % (reply,))
    v = [float(x) for x in m.groups()[:10]]
    return {
        "tip": v[0:3], "pitch": v[3], "joints": v[4:10], "state": m.group(11),
        "pulses_us": [int(x) for x in p.group(1).split()], "flags": int(p.group(2), 16),
        "rx_errors": int(p.group(3)),
    }


class Sim:
    """One firmware-sim process and a pyserial port on its pty."""

    def __init__(self, binary=None, args=()):
        # stdin is a pipe: closing it (or this process dying) stops the simulator.
        self.proc = subprocess.Popen(
            [binary or sim_binary(), *args], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
            stderr=subprocess.PIPE)
        first = self.proc.stdout.readline().decode()
        if not first.startswith("PTY "):
            raise RuntimeError("firmware-sim said %r" % first)
        self.path = first.split(" ", 1)[1].strip()
        self.port = serial.Serial(self.path, 115200, timeout=0.002)
        self.decoder = link.StreamDecoder()
        self.lines, self.messages, self.errors = [], [], []
        # How many bytes were read in all: quiet() watches it.
        self.bytes_in = 0
        # The power-up line, once seen (it may come before the port is open, and be lost).
        self.banner = None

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
        self.bytes_in += len(data)
        n = 0
        now = time.monotonic()
        for kind, value in self.decoder.feed(data):
            n += 1
            {"line": self.lines, "message": self.messages, "error": self.errors}[kind].append(
                (now, value))
        return n

    # ---- text ----

    def quiet(self, quiet_s=0.1, timeout=5.0):
        """Reads until nothing has arrived for `quiet_s`; returns the lines that came meanwhile
        (and keeps them in self.lines)."""
        start = len(self.lines)
        end = time.monotonic() + timeout
        last = time.monotonic()
        before = self.bytes_in
        while time.monotonic() < end:
            self.pump()
            if self.bytes_in != before:
                before, last = self.bytes_in, time.monotonic()
            elif time.monotonic() - last >= quiet_s:
                return [v for _, v in self.lines[start:]]
        raise AssertionError("the port never went quiet (got %r)"
                             % [v for _, v in self.lines[start:]])

    def wait_reply(self, what, timeout=2.0):
        """Waits for lines ending in `ok` or `error: ...`; returns them (and clears them)."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.pump()
            replies = [v for _, v in self.lines]
            if replies and (replies[-1] == "ok" or replies[-1].startswith("error:")):
                self.lines.clear()
                # The power-up line is no reply: on a loaded machine it can arrive late, just
                # before the first answer.
                banner = [v for v in replies if v.startswith("reachlab firmware ")]
                if banner:
                    self.banner = banner[0]
                return [v for v in replies if not v.startswith("reachlab firmware ")]
        raise AssertionError("no reply to %r within %.1f s (got %r)"
                             % (what, timeout, [v for _, v in self.lines]))

    def command(self, line, timeout=2.0):
        """Sends one text line; returns the reply lines up to and including ok / error:."""
        self.pump()
        self.lines.clear()
        self.port.write(line.encode() + b"\r\n")
        return self.wait_reply(line, timeout)

    def type_slowly(self, data, gap_s=0.03):
        """Writes `data` one byte at a time, `gap_s` apart, as a person types; reads meanwhile."""
        for i in range(len(data)):
            self.port.write(data[i:i + 1])
            end = time.monotonic() + gap_s
            while time.monotonic() < end:
                self.pump()

    def report(self, timeout=2.0):
        """M114, parsed (see parse_m114)."""
        return parse_m114(self.command("M114", timeout))

    def wait_text_idle(self, timeout=10.0):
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
        seen = 0
        while time.monotonic() < end:
            if heartbeat_seq is not None and time.monotonic() >= next_beat:
                self.send(link.heartbeat(heartbeat_seq))
                next_beat = time.monotonic() + 0.1
            self.pump()
            for t, m in self.messages[seen:]:
                if predicate(m):
                    return t, m
            seen = len(self.messages)
        raise AssertionError("timed out; last messages %r" % [m for _, m in self.messages[-3:]])
