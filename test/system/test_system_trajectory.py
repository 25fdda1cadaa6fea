#!/usr/bin/env python3
"""The report's square as a trajectory (5.2, config/tasks/trajectory.task): the setpoints ramp
at constant speed, the whole system from images (the demo: plant, tracker, daemon under the
supervisor; port 7834, images 7835), run with k2 = 0 and with the task's k2 = 0.5.

The position law on the arm (an integrator) is, per image row, e' = -k1 e - k2 int(e) + r'
for a setpoint moving at r' = v: with k2 = 0 (type 1) the error settles at the lag v / k1 and
stays there while the ramp lasts; with k2 > 0 (type 2) it is e(t) = v h(t), h the impulse
response of 1 / (s^2 + k1 s + k2), which goes to 0. Asserted on the 6 s ramps (above_left,
back_above_right; the daemon's STATUS error_px, from the images): k2 = 0 holds a flat lag over
the ramp's second half (within 15 % of its median: v / k1); with k2 = 0.5 the error at the
ramp's end is at most 1.6 x the linear loop's v h(6 s) (about 0.24 x the k2 = 0 lag at k1 = 2;
the margin is the 10 Hz cycle and the image-to-twist delay the linear model leaves out), and
below half the k2 = 0 lag; both runs complete, every touch station within 0.5 mm (truth,
scoring only)."""
import json
import math
import os
import re
import unittest

import helpers as H
from hetools import channels, demo, lcmutil

PORT = 7834  # images on 7835
TASK = os.path.join(H.ROOT, "config", "tasks", "trajectory.task")
RAMP_STEPS = ("above_left", "back_above_right")   # the 6 s ramps
RAMP_S = 6.0
K1, K2 = 2.0, 0.5


def impulse(t, k1, k2):
    """Impulse response of 1 / (s^2 + k1 s + k2) at t (real roots)."""
    d = math.sqrt(k1 * k1 - 4 * k2)
    a, b = (k1 - d) / 2, (k1 + d) / 2
    return (math.exp(-a * t) - math.exp(-b * t)) / (b - a)


def run(k2):
    d = H.tmpdir(f"traj-k2-{k2:g}")
    with open(TASK) as f:
        text = f.read()
    text, n = re.subn(r"^let k2 = \S+", f"let k2 = {k2:g}", text, flags=re.M)
    assert n == 1, "trajectory.task has no 'let k2' line"
    task = os.path.join(d, "trajectory.task")
    with open(task, "w") as f:
        f.write(text)
    r = H.handeye("demo", "--port", str(PORT), "--out", d, "--run-dir", os.path.join(d, "run"),
                  "--task", task, timeout=300)
    with open(os.path.join(d, "summary.json")) as f:
        s = json.load(f)
    return r, s, ramp_errors(os.path.join(d, "demo.lcmlog"))


def ramp_errors(path):
    """{step name: [(seconds into the step, error_px)]} of the 6 s ramps, from STATUS."""
    import lcm
    h = lcmutil.types()
    out = {n: [] for n in RAMP_STEPS}
    t0 = {}
    for e in lcm.EventLog(path, "r"):
        if e.channel != channels.STATUS:
            continue
        st = h.status_t.decode(e.data)
        if st.step_name not in out or st.state != h.status_t.STATE_RUNNING:
            continue
        t0.setdefault(st.step_name, st.utime)
        out[st.step_name].append(((st.utime - t0[st.step_name]) / 1e6, st.error_px))
    return out


def median(v):
    v = sorted(v)
    return v[len(v) // 2] if len(v) % 2 else 0.5 * (v[len(v) // 2 - 1] + v[len(v) // 2])


class Trajectory(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.runs = {k2: run(k2) for k2 in (0.0, K2)}

    def test_system__both_runs_complete_touch_stations_within_half_a_mm(self):
        for k2, (r, s, _) in self.runs.items():
            self.assertEqual(r.returncode, 0, f"k2 {k2}: " + (r.stdout + r.stderr)[-3000:])
            self.assertTrue(s["completed"], f"k2 {k2}: {s['notes']}")
            touch = demo.judged(s["stations"])     # the touch stations
            self.assertEqual(len(touch), 3, s["stations"])
            for st in touch:
                self.assertLessEqual(st["true_error_mm"], 0.5, f"k2 {k2}: {st}")
            print(f"MEASURED trajectory.k2_{k2:g}.touch_error_mm_max "
                  f"{max(st['true_error_mm'] for st in touch):.3f}")

    def test_system__integrator_removes_the_ramp_lag(self):
        for step in RAMP_STEPS:
            e0 = [e for t, e in self.runs[0.0][2][step] if RAMP_S / 2 <= t < RAMP_S]
            e2 = [e for t, e in self.runs[K2][2][step] if RAMP_S - 0.5 <= t < RAMP_S]
            self.assertGreaterEqual(len(e0), 10, f"{step}: {self.runs[0.0][2][step]}")
            self.assertGreaterEqual(len(e2), 2, f"{step}: {self.runs[K2][2][step]}")
            lag0 = median(e0)
            self.assertGreater(lag0, 5.0, f"{step}: no ramp to lag behind ({lag0:.2f} px)")
            self.assertLess(max(e0) - min(e0), 0.15 * lag0,
                            f"{step}: k2 = 0 lag not flat: {min(e0):.2f}-{max(e0):.2f} px")
            v = K1 * lag0                                    # px/s, from v / k1
            bound = 1.6 * v * impulse(RAMP_S, K1, K2)
            end = median(e2)
            print(f"MEASURED trajectory.{step}.lag_px k2 0: {lag0:.2f}, k2 {K2:g} at "
                  f"{RAMP_S:g} s: {end:.2f} (linear model {v * impulse(RAMP_S, K1, K2):.2f}, "
                  f"bound {bound:.2f})")
            self.assertLessEqual(end, bound, f"{step}: k2 {K2:g}: {end:.2f} px at the ramp's end")
            self.assertLess(end, 0.5 * lag0, step)


if __name__ == "__main__":
    unittest.main(verbosity=2)
