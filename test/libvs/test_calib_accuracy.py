#!/usr/bin/env python3
"""The calibration's accuracy over noise realisations (build/bin/calib-accuracy): the figures
docs/figures/calib-accuracy.txt holds are what the program prints now ('make figures' rewrites
them), and they are within the bounds docs/libvs.md states: the extrinsics alone within 1 mm
and 0.1 deg in every realisation; with the intrinsics and the path frames within 2 mm and
0.3 deg, at most 5 of 100 realisations beyond 0.2 deg, focal length within 0.5 %; the planned
poses alone leave the rotation undetermined to about 0.2 deg (its median 1-sigma above
0.15 deg: the case the path frames are for); reprojection RMS near the 0.1 px noise (0.1-0.2
per camera, the u, v pair)."""
import os
import subprocess
import unittest

BUILD = os.environ.get("HANDEYE_BUILD", os.path.join(os.path.dirname(__file__), "..", "..",
                                                     "build"))
ROOT = os.environ.get("HANDEYE_ROOT", os.path.join(os.path.dirname(__file__), "..", ".."))
EXE = os.path.join(BUILD, "bin", "calib-accuracy")
FIGURES = os.path.join(ROOT, "docs", "figures", "calib-accuracy.txt")


def rows(text):
    """{(case, camera): {column: value}} of the table; 'a / b' cells give (median, worst)."""
    lines = [ln for ln in text.splitlines() if ln.startswith("| ")]
    head = [c.strip() for c in lines[0].strip("|").split("|")]
    out = {}
    for ln in lines[1:]:
        cells = [c.strip() for c in ln.strip("|").split("|")]
        rec = {}
        for name, cell in zip(head[2:], cells[2:]):
            if "/" in cell:
                rec[name] = tuple(float(x) for x in cell.split("/"))
            elif cell != "-":
                rec[name] = float(cell)
        out[(cells[0], int(cells[1]))] = rec
    return out


class CalibAccuracy(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        r = subprocess.run([EXE], capture_output=True, text=True, timeout=300, cwd=ROOT)
        if r.returncode != 0:
            raise AssertionError(f"calib-accuracy exit {r.returncode}: {r.stderr}")
        cls.text = r.stdout
        cls.t = rows(r.stdout)

    def test_calib__docs_figures_are_current(self):
        with open(FIGURES) as f:
            header, blank, body = f.read().split("\n", 2)
        self.assertIn("make figures", header)
        self.assertEqual(body, self.text, f"{FIGURES} is out of date: run 'make figures'")

    def test_calib__accuracy_within_the_stated_bounds(self):
        self.assertEqual(len(self.t), 6, self.text)
        for cam in (0, 1):
            e = self.t[("extrinsics", cam)]
            self.assertLessEqual(e["error mm"][1], 1.0, e)
            self.assertLessEqual(e["error deg"][1], 0.1, e)
            self.assertEqual(e["beyond 0.2 deg"], 0, e)
            p = self.t[("intrinsics, poses and path frames", cam)]
            self.assertLessEqual(p["error mm"][1], 2.0, p)
            self.assertLessEqual(p["error deg"][1], 0.3, p)
            self.assertLessEqual(p["beyond 0.2 deg"], 5, p)
            self.assertLessEqual(p["focal worst %"], 0.5, p)
            q = self.t[("intrinsics, planned poses", cam)]
            self.assertGreater(q["sigma tilt deg"], 0.15, q)
            self.assertGreater(q["sigma tilt deg"], 2 * p["sigma tilt deg"], (q, p))
            for rec in (e, p, q):
                self.assertTrue(0.1 <= rec["RMS px"] <= 0.2, rec)


if __name__ == "__main__":
    unittest.main(verbosity=2)
