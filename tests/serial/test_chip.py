"""What only the real image can show, in the emulator (`cargo xtask test chip`): the stored
configuration lives in the flash and survives a power cycle and an update that writes
dist/firmware/'s parts again; the image names the build dist/firmware/manifest.json says it is;
the boot time. Under firmware-sim these are skipped, saying why.
"""

import json
import os
import time
import unittest

import reachlab_link as link
from chip import Chip, is_chip

# A setting off the factory values, and the M503 line that shows it.
SETTING = "M250 J0 L-80 U85 V45"
FACTORY_BANNER = ", factory config"


def config_lines(chip):
    """M503's settings, without its last line (whether they are stored) and the ok."""
    return config_report(chip)[0]


def config_report(chip):
    """M503 as (the settings, the line saying whether they are stored)."""
    reply = chip.command("M503")
    assert reply[-1] == "ok", reply
    return reply[:-2], reply[-2]


def banner(chip):
    return chip.banner


def write_parts(flash_path, manifest_path):
    """Writes each part of the manifest into the flash file at its offset, and nothing else,
    as a flasher updating a board does."""
    with open(manifest_path) as f:
        manifest = json.load(f)
    folder = os.path.dirname(manifest_path)
    (build,) = [b for b in manifest["builds"] if b["chipFamily"] == "ESP32-C3"]
    with open(flash_path, "r+b") as flash:
        for part in build["parts"]:
            with open(os.path.join(folder, part["path"]), "rb") as p:
                flash.seek(part["offset"])
                flash.write(p.read())
    return build["parts"]


@unittest.skipUnless(is_chip(), "needs the emulated chip (cargo xtask test chip)")
class FlashRecord(unittest.TestCase):
    def setUp(self):
        t0 = time.monotonic()
        self.chip = Chip()
        self.chip.wait_text_idle(timeout=30)
        print("\n  boot: power-on to banner %.2f s, to idle (soft start done) %.2f s"
              % (self.chip.booted_s, time.monotonic() - t0))
        self.assertIn(FACTORY_BANNER, banner(self.chip), "a fresh board starts from the factory")
        self.factory = config_lines(self.chip)

    def tearDown(self):
        self.chip.close()

    def store_setting(self):
        """Applies SETTING and stores it (M500)."""
        self.assertEqual(self.chip.command(SETTING)[-1], "ok")
        stored = config_lines(self.chip)
        self.assertNotEqual(stored, self.factory, "the setting shows in M503")
        self.assertEqual(self.chip.command("M500")[-1], "ok")
        self.assertEqual(config_report(self.chip), (stored, "; stored"))
        return stored

    def test_a_setting_not_stored_is_gone_after_a_power_cycle(self):
        self.assertEqual(self.chip.command(SETTING)[-1], "ok")
        applied, note = config_report(self.chip)
        self.assertNotEqual(applied, self.factory, "applied at once")
        self.assertIn("not stored", note)
        self.chip.restart()
        self.assertIn(FACTORY_BANNER, banner(self.chip))
        self.assertEqual(config_lines(self.chip), self.factory)
        # The next command is served, and storing works from here.
        self.store_setting()

    def test_a_stored_setting_survives_a_power_cycle(self):
        stored = self.store_setting()
        t0 = time.monotonic()
        self.chip.restart()
        print("  restart: power-on to banner %.2f s (%.2f s with the power cycle)"
              % (self.chip.booted_s, time.monotonic() - t0))
        self.assertNotIn(FACTORY_BANNER, banner(self.chip))
        self.assertEqual(config_lines(self.chip), stored)
        # The factory configuration, applied (M502) and stored (M500), survives too (as a record
        # of the factory values: the banner's "factory config" means no record at all).
        self.assertEqual(self.chip.command("M502")[-1], "ok")
        self.assertEqual(self.chip.command("M500")[-1], "ok")
        self.chip.restart()
        self.assertNotIn(FACTORY_BANNER, banner(self.chip))
        self.assertEqual(config_lines(self.chip), self.factory)

    def test_an_update_part_by_part_keeps_the_configuration(self):
        stored = self.store_setting()
        self.chip._stop()
        # The update: every part of dist/firmware/ written again at its offset.
        parts = write_parts(self.chip.flash, os.environ["REACHLAB_CHIP_PARTS"])
        self.assertEqual([p["path"] for p in parts],
                         ["bootloader.bin", "partition-table.bin", "reachlab.bin"])
        self.chip._boot()
        self.assertNotIn(FACTORY_BANNER, banner(self.chip))
        self.assertEqual(config_lines(self.chip), stored)

    def test_m115_and_the_hello_name_the_dist_build(self):
        with open(os.environ["REACHLAB_CHIP_PARTS"]) as f:
            build = json.load(f)["build"]
        self.assertRegex(build, r"^([0-9a-f]{8}(-dirty)?|unknown)$")
        (about,) = self.chip.command("M115")[:-1]
        self.assertIn(" BUILD:%s " % build, about)
        self.chip.send(link.hello())
        _, hello = self.chip.wait_for(lambda m: m["type"] == "Hello")
        self.assertEqual(hello["build"], build)
        print("  build: %s (M115: %s)" % (build, about))

    def test_wiping_the_nvs_partition_does_lose_it(self):
        """The control: the record really is in nvs (0x9000), so the test above can fail."""
        stored = self.store_setting()
        self.chip._stop()
        with open(self.chip.flash, "r+b") as flash:
            flash.seek(0x9000)
            flash.write(b"\xff" * 0x6000)
        self.chip._boot()
        self.assertIn(FACTORY_BANNER, banner(self.chip))
        self.assertNotEqual(config_lines(self.chip), stored)


# The LEDC peripheral's registers on the ESP32-C3 (TRM: LEDC_LSTIMER0_CONF_REG at +0xA0, channel n's
# LEDC_CHn_CONF0_REG at +0x14·n).
LEDC = 0x60019000
TIMER0_CONF = LEDC + 0xA0


@unittest.skipUnless(is_chip(), "needs the emulated chip (cargo xtask test chip)")
class PwmSetUp(unittest.TestCase):
    """`esp32c3` drops LEDC writes; `esp32c3-picsimlab` keeps the registers, so the image's PWM
    set-up can be read back: timer 0 at 50 Hz with 14-bit duty from the 80 MHz APB clock, and
    all six servo channels on it with their outputs enabled."""

    def test_timer_0_is_50_hz_at_14_bits_and_drives_all_six_channels(self):
        chip = Chip(machine="esp32c3-picsimlab", monitor=True)
        try:
            chip.wait_text_idle(timeout=30)
            (conf,) = chip.read_words(TIMER0_CONF)
            duty_res, divider = conf & 0xF, (conf >> 4) & 0x3FFFF
            # 80 MHz / (50 Hz · 2^14) = 97.65625, in the register's 10.8 fixed point: 25000.
            self.assertEqual((duty_res, divider), (14, 25000), hex(conf))
            print("\n  LEDC timer 0: %d-bit duty, divider %.5f -> %.3f Hz"
                  % (duty_res, divider / 256, 80e6 / (divider / 256 * (1 << duty_res))))
            for channel, conf0 in enumerate(chip.read_words(LEDC, 6 * 5)[::5]):
                self.assertEqual(conf0 & 0b11, 0, "channel %d on timer 0: %#x" % (channel, conf0))
                self.assertTrue(conf0 & 0b100, "channel %d output enabled: %#x" % (channel, conf0))
        finally:
            chip.close()


if __name__ == "__main__":
    unittest.main()
