"""What only the real image can show, in the emulator (`cargo xtask test chip`): the stored
configuration lives in the flash and survives a power cycle and an update that writes
dist/firmware/'s parts again; the boot time. Under firmware-sim these are skipped, saying why.
"""

import json
import os
import time
import unittest

from chip import Chip, is_chip

# A setting off the factory values, and the M503 line that shows it.
SETTING = "M250 J0 L-80 U85 V45"
FACTORY_BANNER = ", factory config"


def config_lines(chip):
    reply = chip.command("M503")
    assert reply[-1] == "ok", reply
    return reply[:-1]


def banner(chip):
    return next(v for _, v in chip.lines if v.startswith("reachlab "))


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
        self.chip = Chip()
        print("\n  boot: power-on to banner %.2f s" % self.chip.booted_s)
        self.assertIn(FACTORY_BANNER, banner(self.chip), "a fresh board starts from the factory")
        self.factory = config_lines(self.chip)

    def tearDown(self):
        self.chip.close()

    def store_setting(self):
        self.assertEqual(self.chip.command(SETTING)[-1], "ok")
        stored = config_lines(self.chip)
        self.assertNotEqual(stored, self.factory, "the setting shows in M503")
        return stored

    def test_a_stored_setting_survives_a_power_cycle(self):
        stored = self.store_setting()
        t0 = time.monotonic()
        self.chip.restart()
        print("  restart: power-on to banner %.2f s (%.2f s with the power cycle)"
              % (self.chip.booted_s, time.monotonic() - t0))
        self.assertNotIn(FACTORY_BANNER, banner(self.chip))
        self.assertEqual(config_lines(self.chip), stored)
        # And the factory reset is stored too (as a record of the factory values: the banner's
        # "factory config" means no record at all).
        self.assertEqual(self.chip.command("M502")[-1], "ok")
        self.chip.restart()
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


if __name__ == "__main__":
    unittest.main()
