#!/usr/bin/env python3
"""tools/hetools/geom.py against common/include/he/geom.h: build/test/geom_cases prints the C
results on fixed inputs (exp and log, the angle between rotations, quaternions, look-at and camera turn, among them zero,
1e-9 rad, near and at pi, and degenerate look-ats); geom.py must give the same within 1e-12
from the same inputs (the log and the quaternion from the C matrices, so each function is
compared on identical input)."""
import json
import math
import os
import subprocess
import sys
import unittest

import numpy as np

ROOT = os.environ.get("HANDEYE_ROOT", os.path.join(os.path.dirname(__file__), "..", ".."))
BUILD = os.environ.get("HANDEYE_BUILD", os.path.join(ROOT, "build"))
sys.path.insert(0, os.path.join(ROOT, "tools"))
from hetools import geom  # noqa: E402

TOL = 1e-12


def cases():
    r = subprocess.run([os.path.join(BUILD, "test", "geom_cases")], capture_output=True,
                       text=True, timeout=30, check=True)
    return json.loads(r.stdout)


class Geom(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.d = cases()

    def close(self, py, c, what):
        err = float(np.max(np.abs(np.ravel(py) - np.ravel(c))))
        self.assertLessEqual(err, TOL, f"{what}: python and C differ by {err:g}")

    def test_geom__exp_and_log_as_the_c_core(self):
        self.assertGreaterEqual(len(self.d["exp_log"]), 10)
        for k in self.d["exp_log"]:
            self.close(geom.so3_exp(k["w"]), k["R"], f"exp {k['w']}")
            R = np.reshape(k["R"], (3, 3))
            self.close(geom.so3_log(R), k["log"], f"log of exp {k['w']}")
            self.close(geom.so3_exp(geom.so3_log(R)), R, f"exp(log(exp {k['w']}))")
            self.close(math.radians(geom.rotation_angle_deg(R, np.reshape(self.d["B"], (3, 3)))),
                       k["angle_to_B"], f"angle of exp {k['w']} to B")

    def test_geom__quaternions_as_the_c_core(self):
        for k in self.d["quat"]:
            self.close(geom.quat_matrix(k["q"]), k["R"], f"quat_matrix {k['q']}")
            self.close(geom.matrix_quat(np.reshape(k["R"], (3, 3))), k["quat"],
                       f"matrix_quat of {k['q']}")
            self.close(geom.q_rotvec(k["quat"]),
                       geom.so3_log(np.reshape(k["R"], (3, 3))), f"q_rotvec {k['q']}")

    def test_geom__look_at_and_camera_turn_as_the_c_core(self):
        degenerate = 0
        for k in self.d["look_at"]:
            if k["R"] is None:
                degenerate += 1
                with self.assertRaises(ValueError):
                    geom.look_at(k["c"], k["look"], k["up"])
                continue
            R = geom.look_at(k["c"], k["look"], k["up"])
            self.close(R, k["R"], f"look_at {k['c']} -> {k['look']}")
            self.close(geom.camera_turn(np.reshape(k["R"], (3, 3)), k["turn"]), k["turned"],
                       f"camera_turn {k['turn']}")
        self.assertEqual(degenerate, 3)


if __name__ == "__main__":
    unittest.main()
