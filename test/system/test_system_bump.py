#!/usr/bin/env python3
"""A camera bumped mid-run (the report's headline claim): the real system under the
supervisor on port 7796 (images 7797), the TRUE camera 1 already 21.2 mm / 2.5 deg off the
daemon's calibration, runs a short square task (touch, above, touch; twice) while
'tools/handeye demo --bump' moves camera 1 by another 30 mm and turns it 3 deg (SIM_CONTROL)
after half of the stations. The task still completes, every touch station within 1 mm TRUE
error (SIM_TRUTH), before and after the bump."""
import os
import unittest

import helpers as H
import realsys
from hetools import channels

PORT = 7796
TASK = """let up = -0.5
task bump
repeat 2
skill position
s tool.sp
p target.sp
k1 2.0
k2 0
tolerance_px 1.0
dwell 0.5
timeout 30
step touch_right
  setpoint tool.sp 0 0
  setpoint target.sp 0 1
step above_right
  setpoint tool.sp 0 0
  setpoint target.sp $up 1
step back_touch_right
  setpoint tool.sp 0 0
  setpoint target.sp 0 1
"""


class Bump(unittest.TestCase):
    def test_system__camera_bumped_mid_run_task_completes_within_1mm(self):
        d = H.tmpdir("bump")
        r, s = realsys.demo(d, realsys.write_config(d, PORT), TASK, "--bump")
        self.assertEqual(r.returncode, 0, r.stdout[-3000:] + r.stderr[-2000:])
        self.assertIs(s["completed"], True, s["notes"])
        self.assertEqual([x["name"] for x in s["stations"]],
                         ["touch_right", "above_right", "back_touch_right"] * 2)
        b = s["bump"]
        self.assertEqual(b["at_station"], 3, "bumped after half of the 6 stations")
        self.assertAlmostEqual(b["measured_translation_mm"], 30.0, delta=0.5)
        self.assertEqual(s["log_counts"].get(channels.SIM_CONTROL), 1)
        for i, st in enumerate(s["stations"]):
            if st["name"].endswith("touch_right"):
                self.assertEqual(st["measured"], "tool.bl to target.tr")
                self.assertLess(st["true_error_mm"], 1.0, (i, st))
        for n, p in s["processes"].items():
            self.assertEqual((p["state"], p["restarts"]), ("READY", 0), n)
        self.assertIn("no process left", r.stdout)


if __name__ == "__main__":
    unittest.main(verbosity=2)
