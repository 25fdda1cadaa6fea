#!/usr/bin/env python3
"""The live stability margin on the real system under the supervisor (ports 7870-7873), the
pose scene (config/scenes/pose.ini, as test_system_pose), the daemon's calibration
config/cameras.ini's nominal cameras.

- Unstable: the TRUE camera 1 bumped by another 5 cm and 8 deg beyond the shipped 21.2 mm /
  2.5 deg (the plant starts with it: the pose scene's tracker does not re-acquire corners that
  jump tens of pixels, so a bump of this size mid-run only takes camera 1's rows out and the
  skill runs on camera 0's); 'tools/handeye stability' says the pair is outside the pose
  skill's stability region. The daemon stops with UNSTABLE_CALIBRATION, naming camera 1, before
  the TRUE error has grown 5 mm the wrong way, and the arm is at rest after.
- Stable: the shipped offset alone. No fault (no false alarm), the task completes, and the
  margin the daemon publishes agrees with the offline tool's within 10 %."""
import json
import os
import subprocess
import threading
import unittest

import helpers as H
import realsys
from hetools import channels, lcmutil

PORT = 7870
BUMP_DP_MM = (0.0, 0.0, 50.0)
BUMP_ROT_DEG = (-8.0, 0.0, 0.0)
from test_system_pose import TASK  # noqa: E402  the pose task of the pose scene


def cameras_file(d, extra_mm=(0, 0, 0), extra_deg=(0, 0, 0)):
    """config/cameras.ini with camera 1's true bump grown by extra (the rotations added as
    vectors: within a fraction of a degree of the plant's composition for these angles)."""
    with open(os.path.join(H.ROOT, "config", "cameras.ini")) as f:
        text = f.read()
    b = [10 + extra_mm[0], 18 + extra_mm[1], -5 + extra_mm[2]]
    r = [extra_deg[0], extra_deg[1], 2.5 + extra_deg[2]]
    text = text.replace("bump_mm = 10, 18, -5", "bump_mm = " + ", ".join(f"{x:g}" for x in b))
    text = text.replace("bump_rot_deg = 0, 0, 2.5", "bump_rot_deg = " + ", ".join(f"{x:g}" for x in r))
    path = os.path.join(d, f"cameras-{len(os.listdir(d))}.ini")
    with open(path, "w") as f:
        f.write(text)
    return path


def offline(cams, truth):
    """The stability tool's margin for the pose skill at the truth's geometry."""
    pts = dict(zip(truth.point_names, truth.points_mm))
    lines = dict(zip(truth.line_names, zip(truth.line_d_mm, truth.line_v)))
    L, M = lines["tool.bottom"], lines["tool.left"]
    args = [H.HANDEYE, "stability", "--cameras", cams, "--skill", "pose", "--point",
            *map(str, pts["mark_p.tr"]), "--lines", *map(str, [*L[0], *L[1], *M[0], *M[1]]),
            "--targets", *map(str, [*pts["mark_p.tr"], *pts["mark_s.tl"], *pts["mark_t.br"]])]
    return json.loads(subprocess.run(args, capture_output=True, text=True, check=True).stdout)


class Watcher:
    """The margins STATUS publishes while the pose skill runs."""

    def __init__(self, port):
        import lcm
        self.h = lcmutil.types()
        self.lc = lcm.LCM(H.url(port))
        self.margins = []
        self.lc.subscribe(channels.STATUS, self.on_status)

    def on_status(self, ch, data):
        st = self.h.status_t.decode(data)
        if (st.state == self.h.status_t.STATE_RUNNING and st.margin_camera >= 0
                and st.skill == self.h.skill_request_t.SKILL_POSE):
            self.margins.append(st.margin)

    def run(self, done):
        while not done.is_set():
            self.lc.handle_timeout(50)



def run(d, port, cams=None):
    """The pose task on the pose scene (the plant's true cameras from cams), watched: (the
    demo's CompletedProcess, its summary, the margins published while the skill ran)."""
    plant = "--set sim.scene=config/scenes/pose.ini" + (f" --set sim.cameras={cams}" if cams else "")
    cfg = realsys.write_config(d, port, plant_args=plant,
                               tracker_args="--config config/scenes/pose-tracker.ini")
    w, done = Watcher(port), threading.Event()
    t = threading.Thread(target=w.run, args=(done,))
    t.start()
    try:
        r, s = realsys.demo(d, cfg, TASK, "--tracker-config", "config/scenes/pose-tracker.ini")
    finally:
        done.set()
        t.join()
    return r, s, w.margins


class Margin(unittest.TestCase):
    def test_system__camera_outside_region_stops_before_5mm_wrong_way(self):
        d = H.tmpdir("unstable")
        cams = cameras_file(d, BUMP_DP_MM, BUMP_ROT_DEG)
        r, s, margins = run(d, PORT, cams)
        st = s["stability"]
        t0 = realsys.first_truth(s["log"])
        off = offline(cams, t0)
        print(f"unstable: stability {st}, offline {off['margin']:.3f}, margins published "
              f"{[round(m, 3) for m in margins]}", flush=True)
        self.assertLessEqual(off["margin"], 0.0, off)   # outside the region
        self.assertEqual(st["stopped"], "UNSTABLE_CALIBRATION", (st, s["notes"]))
        self.assertIsNotNone(st["wrong_way_mm"], st)
        self.assertLess(st["wrong_way_mm"], 5.0, st)
        self.assertEqual(st["margin_camera"], 1, st)
        self.assertIn("camera 1's model disagrees most", r.stdout + r.stderr)
        self.assertFalse([n for n in s["notes"] if "not at rest" in n], s["notes"])

    def test_system__shipped_offset_no_false_alarm_margin_agrees_offline(self):
        d = H.tmpdir("margin")
        r, s, margins = run(d, PORT + 2)
        self.assertEqual(r.returncode, 0, r.stdout[-3000:] + r.stderr[-2000:])
        self.assertIs(s["completed"], True, s["notes"])
        self.assertIsNone(s["stability"]["stopped"], s["stability"])
        off = offline(os.path.join(H.ROOT, "config", "cameras.ini"), realsys.first_truth(s["log"]))
        self.assertTrue(margins, "no margin published")
        online = sorted(margins)[len(margins) // 2]
        print(f"margin: online median {online:.3f} of {len(margins)} (min {min(margins):.3f}), "
              f"offline {off['margin']:.3f}", flush=True)
        self.assertLess(abs(online - off["margin"]), 0.1 * abs(off["margin"]))


if __name__ == "__main__":
    unittest.main(verbosity=2)
