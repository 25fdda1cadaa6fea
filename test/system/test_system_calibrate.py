#!/usr/bin/env python3
"""Calibration by tracking the arm, then the task, on the real system (port 7822, images
7823): the daemon starts from a calibration 5 cm and 5 deg off with focal lengths 10 % off
('tools/handeye cameras perturb'); 'tools/handeye demo --calibrate --intrinsics --strict'
finds the corners in the images, calibrates ('tools/handeye calibrate': the arm through the
planned poses, handeye-calib-solve) and runs a touch station on the result. Asserts, against
the plant's true cameras (SIM_TRUTH): each camera within 2 mm and 0.2 deg, focal within 1 %,
reprojection RMS <= 0.3 px, <= 15 s of motion; the touch station within 1 mm."""
import os
import unittest

import helpers as H
import realsys

PORT = 7822
TASK = realsys.TOUCH_TASK


class Calibrate(unittest.TestCase):
    def test_system__calibrate_from_a_bad_start_then_touch(self):
        d = H.tmpdir("calib")
        bad = os.path.join(d, "bad.ini")
        r = H.handeye("cameras", "perturb", "--shift-mm", "50", "--rot-deg", "5", "--focal",
                      "1.1", "--out", bad)
        self.assertEqual(r.returncode, 0, r.stderr)
        r, s = realsys.demo(d, realsys.write_config(d, PORT), TASK, "--calibrate",
                            "--intrinsics", "--cameras", bad, timeout=300)
        self.assertEqual(r.returncode, 0, r.stdout[-3000:] + r.stderr[-2000:])
        self.assertGreaterEqual(s["camera_offset"]["translation_mm"], 50.0)
        self.assertGreaterEqual(s["camera_offset"]["rotation_deg"], 5.0)
        c = s["calibration"]
        self.assertEqual(len(c["cameras"]), 2, c)
        for i, cam in enumerate(c["cameras"]):
            print(f"MEASURED calibrate.camera{i} {cam}")
            self.assertLessEqual(cam["translation_error_mm"], 2.0, cam)
            self.assertLessEqual(cam["rotation_error_deg"], 0.2, cam)
            self.assertLessEqual(abs(cam["focal_error_pct"]), 1.0, cam)
            self.assertLessEqual(cam["reprojection_rms_px"], 0.3, cam)
        self.assertLessEqual(c["motion_s"], 15.0, c)
        print(f"MEASURED calibrate.motion_s {c['motion_s']} solve_ms {c['solve_ms']}")
        self.assertEqual(len(s["stations"]), 1, s["stations"])
        for st in s["stations"]:
            self.assertLess(st["true_error_mm"], 1.0, st)
        print(f"MEASURED calibrate.touch_mm {[st['true_error_mm'] for st in s['stations']]}")


if __name__ == "__main__":
    unittest.main(verbosity=2)
