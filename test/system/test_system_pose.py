#!/usr/bin/env python3
"""Pose skill (beta, eq. 11-13) on the real system: plant_sim with
config/scenes/pose.ini (three marker plates and the tool disk), the tracker with
config/scenes/pose-tracker.ini (marker corners; the tool's bottom and left edges as line2
features), handeyed, under the supervisor on port 7794 (images 7795); the TRUE camera 1 off
the calibration by 21.2 mm / 2.5 deg. Goal: P = mark_p.tr and S = mark_s.tl on L = tool.bottom,
T = mark_t.br on M = tool.left (20 mm down and a 5 deg turn from home). The TRUE
error from SIM_TRUTH must be < 1 mm (P, S, T from the true tool edge lines) and < 1 deg
(the true bottom edge vs the line through the true P and S; the true disk plane vs the plane
of the true P, S, T)."""
import math
import unittest

import numpy as np

import helpers as H
import realsys

PORT = 7794
TASK = """task pose
skill pose
p mark_p.tr
s mark_s.tl
t mark_t.br
l tool.bottom
m tool.left
k1 1.5
tolerance_px 0.5
dwell 0.5
timeout 40
step pose
"""


def dist_to_line(x, d, v):
    x, d, v = (np.asarray(a, float) for a in (x, d, v))
    v = v / np.linalg.norm(v)
    r = x - d
    return float(np.linalg.norm(r - r.dot(v) * v))


def angle_deg(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    c = abs(a.dot(b)) / (np.linalg.norm(a) * np.linalg.norm(b))
    return math.degrees(math.acos(min(1.0, c)))


# the online calibration's tool points: pose.ini's disk (centre (1.5, -80, -78), turned 40 deg
# about x), its corners bl, br, tr, tl in the tool frame
POSE_TOOL_ONLINE = ("--set online.offsets_mm=1.5,-84.261,-142.930,1.5,-15.317,-85.079,"
                    "1.5,-75.739,-13.070,1.5,-144.683,-70.921")


class Pose(unittest.TestCase):
    def test_system__pose_skill_true_error_below_1mm_1deg(self):
        d = H.tmpdir("pose")
        cfg = realsys.write_config(d, PORT, plant_args="--set sim.scene=config/scenes/pose.ini",
                                   tracker_args="--config config/scenes/pose-tracker.ini",
                                   daemon_args=POSE_TOOL_ONLINE)
        r, s = realsys.demo(d, cfg, TASK, "--tracker-config", "config/scenes/pose-tracker.ini")
        self.assertEqual(s["acquisition"]["source"], "images", s.get("acquisition"))
        self.assertEqual(r.returncode, 0, r.stdout[-3000:] + r.stderr[-2000:])
        self.assertIs(s["completed"], True, s["notes"])
        t = realsys.last_truth(s["log"])
        pts = {n: np.asarray(p) for n, p in zip(t.point_names, t.points_mm)}
        lines = {n: (d_, v) for n, d_, v in zip(t.line_names, t.line_d_mm, t.line_v)}
        P, S, T = pts["mark_p.tr"], pts["mark_s.tl"], pts["mark_t.br"]
        bottom, left = lines["tool.bottom"], lines["tool.left"]
        err = {"P": dist_to_line(P, *bottom), "S": dist_to_line(S, *bottom),
               "T": dist_to_line(T, *left)}
        normal = np.cross(bottom[1], left[1])
        ang = {"bottom vs PS": angle_deg(bottom[1], S - P),
               "plane": angle_deg(normal, np.cross(S - P, T - P))}
        print(f"pose: true errors {err} mm, {ang} deg", flush=True)
        for k, e in err.items():
            self.assertLess(e, 1.0, (k, err))
        for k, a in ang.items():
            self.assertLess(a, 1.0, (k, ang))
        # it really turned: the bottom edge is held at 40 deg at home, 45 deg at the goal
        home_bottom = np.array([0.0, math.cos(math.radians(40)), math.sin(math.radians(40))])
        self.assertGreater(angle_deg(bottom[1], home_bottom), 4.0)
        for n, p in s["processes"].items():
            self.assertEqual((p["state"], p["restarts"]), ("READY", 0), n)


if __name__ == "__main__":
    unittest.main(verbosity=2)
