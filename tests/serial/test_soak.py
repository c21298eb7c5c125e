"""A short soak (soak.py) as a test: ten seconds of the page's stream over a flaky line.

Seed 1 over 500 frames damages 15 of them, six cut short and one with its closing 0x00 flipped:
each of those seven used to take the good frame after it down too (a frame that lost its closing
zero swallowed the next one's opening zero), which this test catches.
"""

import unittest

import soak

SECONDS = 10
SEED = 1


class Soak(unittest.TestCase):
    def test_flaky_line_costs_only_the_damaged_frames(self):
        r = soak.run_soak(seconds=SECONDS, rate_hz=50, flip_percent=2, cut_percent=0.5,
                          seed=SEED)
        print("\n" + soak.describe(r))
        f = r["frames"]
        # The run exercised what it is meant to: both kinds of damage, statuses streaming.
        self.assertGreater(f["cut"], 0, r["frames"])
        self.assertGreater(f["flipped"], 0, r["frames"])
        self.assertGreater(r["status"]["during_stream"], 0, r["status"])
        self.assertEqual(r["exit_status"], 0)

        self.assertEqual(r["damaged_accepted"], 0,
                         "damaged frames acked: %s" % r["damaged_accepted_seqs"])
        self.assertEqual(
            r["good_unacked"], [],
            "%d of %d good frames not acked; each with the frame sent before it"
            % (len(r["good_unacked"]), f["good"]))
        self.assertEqual(r["good_acked"], f["good"])
        fp = r["final_pose"]
        self.assertIsNotNone(fp["device_cdeg"], fp)
        for device, commanded in zip(fp["device_cdeg"], fp["commanded_cdeg"]):
            self.assertLessEqual(abs(device - commanded), soak.POSE_TOLERANCE_CDEG, fp)
        self.assertEqual(r["failures"], [])


if __name__ == "__main__":
    unittest.main()
