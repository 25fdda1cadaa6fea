#!/usr/bin/env python3
"""Position skill (alpha, eq. 9-10) on the real system: plant_sim, tracker and
handeyed under the supervisor, udpm ttl=0 on port 7792 (images 7793), the TRUE camera 1 off
the daemon's calibration by config/cameras.ini's 21.2 mm / 2.5 deg. tool.bl is driven onto
target.tr; the TRUE distance of the two corners (SIM_TRUTH) must be < 1 mm."""
import math
import os
import unittest

import helpers as H
import realsys

PORT = 7792
TASK = realsys.TOUCH_TASK


class Position(unittest.TestCase):
    def test_system__position_skill_true_error_below_1mm(self):
        d = H.tmpdir("pos")
        r, s = realsys.demo(d, realsys.write_config(d, PORT), TASK)
        self.assertEqual(r.returncode, 0, r.stdout[-3000:] + r.stderr[-2000:])
        self.assertIs(s["completed"], True, s["notes"])
        self.assertGreaterEqual(s["camera_offset"]["translation_mm"], 20.0)
        self.assertGreaterEqual(s["camera_offset"]["rotation_deg"], 2.0)
        # the corners were found in the images, not placed from SIM_TRUTH
        acq = s["acquisition"]
        self.assertEqual(acq["source"], "images", acq)
        self.assertEqual(acq["corners"], 16, acq)
        self.assertLess(acq["max_corner_error_px"], 1.0, acq)
        print(f"MEASURED position.acquisition {acq}")
        self.assertEqual(len(s["stations"]), 1, s["stations"])
        st = s["stations"][0]
        self.assertEqual(st["measured"], "tool.bl to target.tr")
        self.assertLess(st["true_error_mm"], 1.0, st)
        # the same from the last SIM_TRUTH of the log (the arm at rest after DONE)
        t = realsys.last_truth(s["log"])
        pts = dict(zip(t.point_names, t.points_mm))
        self.assertLess(math.dist(pts["tool.bl"], pts["target.tr"]), 1.0)
        # it moved there: home is 50 mm away (docs/plant_sim.md)
        self.assertGreater(st["move_time_s"], 0.5)
        for n, p in s["processes"].items():
            self.assertEqual((p["state"], p["restarts"]), ("READY", 0), n)
        self.assertIn("no process left", r.stdout)


if __name__ == "__main__":
    unittest.main(verbosity=2)
