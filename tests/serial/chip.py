"""The real ESP32-C3 image in an emulator, as a drop-in for firmware-sim in the serial tests.

`cargo xtask test chip` boots `dist/firmware/`'s parts (bootloader, partition table, app, merged
into one flash file at their offsets) in Espressif's QEMU machine `esp32c3` and runs this suite
with REACHLAB_DEVICE=chip. Then `device()` gives a `Chip` instead of a `Sim`: the same methods,
the same tests, over the chip's UART0 (which the emulator serves on a TCP socket).

Environment (xtask sets it):
  REACHLAB_DEVICE=chip      use the emulator instead of firmware-sim
  REACHLAB_ESP_QEMU         qemu-system-riscv32 with the esp32c3 machine
  REACHLAB_ESP_QEMU_BIOS    its ROM folder (-L), when it is not where QEMU looks by itself
  REACHLAB_CHIP_FLASH       the merged 4 MB flash file; each Chip boots a copy of its own
  REACHLAB_CHIP_PARTS       dist/firmware/manifest.json, for tests that flash parts again
"""

import json
import os
import re
import shutil
import socket
import subprocess
import tempfile
import time

import serial

import reachlab_link as link
from sim import Sim

# How long the emulated chip may take from power-on to answering (it boots in about 1 s here;
# a loaded machine is slower).
BOOT_TIMEOUT_S = 30.0


def is_chip():
    return os.environ.get("REACHLAB_DEVICE") == "chip"


def device():
    """The device under test: the emulated chip with REACHLAB_DEVICE=chip, else firmware-sim."""
    return Chip() if is_chip() else Sim()


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _require(name):
    value = os.environ.get(name)
    if not value:
        raise RuntimeError("%s is not set: run the chip tests with `cargo xtask test chip`" % name)
    return value


class Chip(Sim):
    """One emulated ESP32-C3 running the image, and a pyserial port on its UART0.

    `flash` is the flash file to boot; by default a fresh copy of REACHLAB_CHIP_FLASH, so every
    Chip starts from an erased configuration, as a new board does. `restart()` powers the same
    flash up again (what a stored configuration must survive).
    """

    def __init__(self, flash=None, machine="esp32c3", monitor=False):
        """`machine`: QEMU's `esp32c3`, or `esp32c3-picsimlab` (which also models LEDC's
        registers); `monitor`: open QEMU's monitor too, for `read_words`."""
        self.machine = machine
        self.monitor_port = _free_port() if monitor else None
        self.qemu = _require("REACHLAB_ESP_QEMU")
        self.bios = os.environ.get("REACHLAB_ESP_QEMU_BIOS")
        self.tmp = None
        if flash is None:
            self.tmp = tempfile.mkdtemp(prefix="reachlab-chip-")
            flash = os.path.join(self.tmp, "flash.bin")
            shutil.copyfile(_require("REACHLAB_CHIP_FLASH"), flash)
        self.flash = flash
        self.proc = None
        self.port = None
        self._boot()

    def _boot(self):
        tcp = _free_port()
        args = [self.qemu, "-machine", self.machine, "-display", "none", "-monitor", "none",
                "-drive", "file=%s,if=mtd,format=raw" % self.flash,
                # wait=on: the chip does not start until the test is connected, so nothing it
                # says at power-up (the ROM, the bootloader, the banner) is missed.
                "-serial", "tcp:127.0.0.1:%d,server=on,wait=on" % tcp]
        if self.monitor_port:
            # QMP (JSON) rather than the human monitor's TCP console, which this QEMU does not
            # answer; its human-monitor-command runs the same commands.
            args += ["-qmp", "tcp:127.0.0.1:%d,server=on,wait=off" % self.monitor_port]
        if self.bios:
            args[1:1] = ["-L", self.bios]
        self.proc = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.PIPE)
        end = time.monotonic() + 10.0
        while True:
            try:
                self.port = serial.serial_for_url("socket://127.0.0.1:%d" % tcp, timeout=0.002)
                break
            except serial.SerialException:
                if self.proc.poll() is not None or time.monotonic() > end:
                    err = self.proc.stderr.read().decode(errors="replace") if self.proc.poll() is not None else ""
                    self.close()
                    raise RuntimeError("the emulator did not open its serial port: %s" % err)
                time.sleep(0.05)
        self.path = "socket://127.0.0.1:%d" % tcp
        self.decoder = link.StreamDecoder()
        self.lines, self.messages, self.errors = [], [], []
        self.bytes_in = 0
        self.booted_s = self._wait_banner()

    def _wait_banner(self):
        """Reads until the firmware's power-up banner; returns the seconds from connecting."""
        start = time.monotonic()
        while time.monotonic() - start < BOOT_TIMEOUT_S:
            self.pump()
            said = [v for _, v in self.lines if v.startswith("reachlab ")]
            if said:
                # The power-up line, kept: later commands clear self.lines.
                self.banner = said[0]
                return time.monotonic() - start
            if self.proc.poll() is not None:
                break
        raise AssertionError("the chip did not boot within %.0f s (said %r)"
                             % (BOOT_TIMEOUT_S, [v for _, v in self.lines][-5:]))

    def read_words(self, address, count=1):
        """`count` 32-bit words of the chip's memory from `address` (a peripheral's registers),
        through QEMU's monitor (QMP, the human monitor's `xp`)."""
        if not self.monitor_port:
            raise RuntimeError("this Chip was started without monitor=True")
        with socket.create_connection(("127.0.0.1", self.monitor_port), timeout=5) as qmp:
            f = qmp.makefile("rwb")

            def call(command, **arguments):
                f.write(json.dumps({"execute": command, "arguments": arguments}).encode() + b"\n")
                f.flush()
                while True:
                    reply = json.loads(f.readline())
                    if "return" in reply:
                        return reply["return"]
                    if "error" in reply:
                        raise RuntimeError("QMP %s: %s" % (command, reply["error"]))
                    # Anything else is an event; read on.

            json.loads(f.readline())  # the greeting
            call("qmp_capabilities")
            text = call("human-monitor-command",
                        **{"command-line": "xp /%dwx 0x%x" % (count, address)})
        words = []
        for line in text.splitlines():
            m = re.match(r"^\s*[0-9a-fA-F]+:((?:\s+0x[0-9a-fA-F]+)+)\s*$", line)
            if m:
                words += [int(w, 16) for w in m.group(1).split()]
        if len(words) != count:
            raise RuntimeError("QEMU's monitor answered %r" % text)
        return words

    def _stop(self):
        if self.port is not None:
            self.port.close()
            self.port = None
        if self.proc is not None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
            self.proc.stderr.close()
            self.proc = None

    def restart(self):
        """Power-cycles the chip on the same flash; returns once it has booted again."""
        self._stop()
        self._boot()

    def close(self):
        self._stop()
        if self.tmp:
            shutil.rmtree(self.tmp, ignore_errors=True)
            self.tmp = None
        return 0
