#!/usr/bin/env python3
"""Online calibration against a hard bump: the real system under the supervisor on port 7880
(images 7881), config/system.ini as shipped ([online] enabled in handeyed's args), runs the
square task (config/tasks/square.task: 7 stations, twice) while 'tools/handeye demo' bumps
camera 1 by 5 cm and 8 deg (--bump-mm 0 50 0 --bump-rot-deg 0 0 8, world frame, about the
camera centre) after half of the stations. The task completes with every touch station within
1 mm TRUE error (SIM_TRUTH); the daemon's calibration ends within 1 mm and 0.1 deg of the true
cameras (both: camera 0 was right, camera 1 is 21 mm / 2.5 deg off its file before the bump and
another 50 mm / 8 deg after it); the saved estimate (the demo's cameras-online.ini, written as
'tools/handeye calibration save' does) is a cameras file the daemon accepts.
With --no-adapt (port 7882/7883, a short touch-above-touch task) the daemon's calibration stays
the file's: no update, and camera 1 ends as far from the truth as the file and the bump put it
(whether the task then completes is the stability margin's business, not asserted here)."""
import os
import subprocess
import unittest

import helpers as H
import realsys

PORT = 7880
PORT_NO_ADAPT = 7882
SHORT_TASK = """let up = -0.5
task short
repeat 2
skill position
s tool.sp
p target.sp
k1 2.0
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


class Online(unittest.TestCase):
    def test_system__camera_bumped_5cm_8deg_square_completes_within_1mm(self):
        d = H.tmpdir("online")
        with open(os.path.join(H.ROOT, "config", "tasks", "square.task")) as f:
            task = f.read()
        r, s = realsys.demo(d, realsys.write_config(d, PORT), task, "--bump-mm", "0", "50", "0",
                            "--bump-rot-deg", "0", "0", "8", timeout=400)
        self.assertEqual(r.returncode, 0, r.stdout[-3000:] + r.stderr[-2000:])
        self.assertIs(s["completed"], True, s["notes"])
        b = s["bump"]
        self.assertEqual(b["at_station"], 7, "bumped after half of the 14 stations")
        self.assertAlmostEqual(b["measured_translation_mm"], 50.0, delta=0.5)
        self.assertAlmostEqual(b["measured_rotation_deg"], 8.0, delta=0.05)
        touches = [st for st in s["stations"] if "touch" in st["name"]]
        self.assertEqual(len(touches), 6, s["stations"])
        for st in touches:
            self.assertLess(st["true_error_mm"], 1.0, st)
        on = s["calibration_online"]
        self.assertIs(on["enabled"], True)
        self.assertGreaterEqual(on["updates"], 4, on)   # 50 mm at <= 15 mm a switch
        for i, c in enumerate(on["cameras"]):
            self.assertLess(c["final_translation_error_mm"], 1.0, (i, c))
            self.assertLess(c["final_rotation_error_deg"], 0.1, (i, c))
        self.assertGreater(on["cameras"][1]["drift_mm"], 60.0, on["cameras"][1])
        # the saved estimate: a cameras file the daemon loads (a replay of an empty log loads the
        # configuration and exits 0; a bad cameras file exits 2)
        self.assertTrue(os.path.isfile(on["file"]), on)
        empty = os.path.join(d, "empty.lcmlog")
        open(empty, "w").close()
        p = subprocess.run([os.path.join(H.BUILD, "bin", "handeyed"), "--config",
                            os.path.join(H.ROOT, "config", "handeyed.ini"), "--set",
                            f"daemon.cameras={on['file']}", "--replay", empty,
                            os.path.join(d, "replay-out.lcmlog")],
                           capture_output=True, text=True, timeout=30)
        self.assertEqual(p.returncode, 0, p.stderr)
        for n, p in s["processes"].items():
            self.assertEqual((p["state"], p["restarts"]), ("READY", 0), n)

    def test_system__no_adapt_keeps_the_file_calibration(self):
        d = H.tmpdir("online-off")
        r, s = realsys.demo(d, realsys.write_config(d, PORT_NO_ADAPT), SHORT_TASK, "--bump-mm",
                            "0", "50", "0", "--bump-rot-deg", "0", "0", "8", "--no-adapt",
                            timeout=300)
        self.assertEqual(s["bump"]["at_station"], 3, (r.stdout[-3000:], s["notes"]))
        on = s["calibration_online"]
        self.assertIs(on["enabled"], False, on)
        self.assertEqual((on["updates"], on["rollbacks"]), (0, 0), on)
        c0, c1 = on["cameras"]
        self.assertLess(c0["final_translation_error_mm"], 0.01, c0)
        self.assertEqual((c1["drift_mm"], c1["drift_deg"]), (0.0, 0.0), c1)
        # the file's 21.2 mm / 2.5 deg and the bump's 50 mm / 8 deg
        self.assertGreater(c1["final_translation_error_mm"], 60.0, c1)
        self.assertGreater(c1["final_rotation_error_deg"], 10.0, c1)


if __name__ == "__main__":
    unittest.main(verbosity=2)
