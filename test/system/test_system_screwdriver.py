#!/usr/bin/env python3
"""The screwdriver on the screw (Figure 4 of the report, upper right) with the real processes:
'tools/handeye demo --task config/tasks/screwdriver.task' runs the task in its world (the
task's scene and tracker config), every corner found in the images, camera 1 off its
calibration by config/cameras.ini's 2 cm / 2.5 deg; the summary's "final" from SIM_TRUTH: the
tip on the screw's axis within 1 mm, the axes within 1 deg, the tip on the head. The tip starts
far from the head (the first SIM_TRUTH of the log). Also hetools.score_screw on exact
geometry. Port 7860 (images 7861)."""
import json
import math
import os
import unittest

import helpers as H
import realsys
from hetools import paths, score_screw

PORT = 7860  # images on 7861 (config/system.ini: images_port = port + 1)
TASK = os.path.join(paths.ROOT, "config", "tasks", "screwdriver.task")


def plate(name, centre, up, right, w, h):
    """The four named corners of a plate (centre, unit up and right, width, height)."""
    def at(sx, sz):
        return [c + sx * w / 2 * r + sz * h / 2 * u for c, r, u in zip(centre, right, up)]
    return {f"{name}.bl": at(-1, -1), f"{name}.br": at(1, -1), f"{name}.tr": at(1, 1),
            f"{name}.tl": at(-1, 1)}



class Score(unittest.TestCase):
    def test_system__score_screw_on_exact_geometry(self):
        a = math.radians(10)
        up, right = (0, -math.sin(a), math.cos(a)), (0, math.cos(a), math.sin(a))
        p = plate("screw", (350, 20, 70), up, right, 20, 60)
        p.update(plate("head", [c + 44 * u for c, u in zip((350, 20, 70), up)], up, right, 56, 16))
        head = [c + 52 * u for c, u in zip((350, 20, 70), up)]
        # the screwdriver on the axis, its tip on the head: all zero, inserted
        p.update(plate("tool", [c + 50 * u for c, u in zip(head, up)], up, right, 20, 100))
        f = score_screw.score(p)
        self.assertLess(f["lateral_error_mm"], 1e-9)
        self.assertLess(f["angle_error_deg"], 1e-5)
        self.assertTrue(f["inserted"])
        # 0.6 mm aside and 0.7 mm up: 0.6 mm lateral, 0.92 mm from the head, inserted; 1.2 mm up
        # (1.34 mm from the head): not
        for d_up, inserted in ((0.7, True), (1.2, False)):
            c = [h0 + 0.6 * r + (50 + d_up) * u for h0, r, u in zip(head, right, up)]
            p.update(plate("tool", c, up, right, 20, 100))
            f = score_screw.score(p)
            self.assertAlmostEqual(f["lateral_error_mm"], 0.6, places=3)
            self.assertAlmostEqual(f["tip_to_head_mm"], math.hypot(0.6, d_up), places=3)
            self.assertIs(f["inserted"], inserted)
        # the screw leans 10 deg, an upright screwdriver is 10 deg off; a corner missing: None
        tool = plate("tool", (350, 60, 170), (0, 0, 1), (0, 1, 0), 20, 100)
        p.update(tool)
        self.assertAlmostEqual(score_screw.score(p)["angle_error_deg"], 10.0, places=3)
        del p["head.tl"]
        self.assertIsNone(score_screw.score(p))


class Screwdriver(unittest.TestCase):
    def test_system__screwdriver_on_the_screw_within_1mm_1deg(self):
        d = H.tmpdir("screwdriver")
        r = H.handeye("demo", "--port", str(PORT), "--out", d, "--run-dir",
                      os.path.join(d, "run"), "--task", TASK, timeout=280)
        out = r.stdout + r.stderr
        self.assertEqual(r.returncode, 0, out)
        with open(os.path.join(d, "summary.json")) as f:
            s = json.load(f)
        self.assertIs(s["completed"], True, s["notes"])
        self.assertEqual([st["name"] for st in s["stations"]], ["align", "insert"])
        # the corners from the images, camera 1 off its calibration by >= 2 cm and >= 2 deg
        self.assertEqual(s["acquisition"]["source"], "images")
        self.assertEqual(s["acquisition"]["corners"], 24)
        self.assertGreaterEqual(s["camera_offset"]["translation_mm"], 20.0)
        self.assertGreaterEqual(s["camera_offset"]["rotation_deg"], 2.0)
        # the targets, true errors from SIM_TRUTH
        fin = s["final"]
        print(f"{score_screw.describe(fin)}; task "
              f"{sum(st['converged_s'] for st in s['stations']):.1f} s")
        self.assertLessEqual(fin["lateral_error_mm"], 1.0, fin)
        self.assertLessEqual(fin["angle_error_deg"], 1.0, fin)
        self.assertIs(fin["inserted"], True, fin)
        # ... from a start far from there: the tip 100 mm from the head, the axes 10 deg apart
        start = score_screw.final(realsys.first_truth(s["log"]))
        self.assertGreater(start["tip_to_head_mm"], 50.0, start)
        self.assertGreater(start["angle_error_deg"], 5.0, start)
        for n, p in s["processes"].items():
            self.assertEqual((p["state"], p["restarts"]), ("READY", 0), n)
        self.assertIn("no process left", r.stdout)


if __name__ == "__main__":
    unittest.main(verbosity=2)
