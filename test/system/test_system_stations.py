#!/usr/bin/env python3
"""The demo's task run (hetools.demo.TaskRun) against a scripted daemon and a scripted
SIM_TRUTH: every visit of a step of the square task is one station, its true error is the
distance named in SQUARE_STATIONS, computed from SIM_TRUTH, and the task counts as completed
only on DONE for its request id. Port 7791."""
import math
import os
import threading
import time
import unittest

import helpers as H
from hetools import channels, demo

PORT = 7791
W = 90.0                                       # target width tl -> tr, mm
TARGET = {"target.bl": (350.0, -45.0, 50.0), "target.br": (350.0, 45.0, 50.0),
          "target.tl": (350.0, -45.0, 144.0), "target.tr": (350.0, 45.0, 144.0)}
# per step: (step name, tool corner, where it is) -> expected true error
PLAN = [("touch_right", "tool.bl", (350.3, 45.4, 144.0), 0.5),
        ("above_right", "tool.bl", (350.0, 45.0, 144.0 + 0.5 * W + 0.8), 0.8),
        ("above_left", "tool.br", (350.0, -45.0 + 0.6, 144.0 + 0.5 * W), 0.6),
        ("touch_left", "tool.br", (350.0, -45.0, 144.0 - 0.9), 0.9)]


class FakeSystem:
    """A scripted daemon (STATUS) and plant (SIM_TRUTH) on one bus."""

    def __init__(self, final_state):
        import lcm
        self.lc = lcm.LCM(H.url(PORT))
        self.final_state = final_state
        self.lc.subscribe(channels.SKILL, self.on_request)
        self.lc.subscribe(channels.SIM_CONTROL, self.on_sim_control)
        self.requests = []
        self.seen = set()
        self.sim_controls = []
        self.stop = threading.Event()
        self.t = threading.Thread(target=self.pump, daemon=True)
        self.t.start()

    def pump(self):
        while not self.stop.is_set():
            self.lc.handle_timeout(20)

    def on_request(self, ch, data):
        from handeye import skill_request_t
        r = skill_request_t.decode(data)
        H.ack(self.lc, r, "handeyed", ch)
        if (r.sender, r.seq) in self.seen:    # a copy: answered, not applied again
            return
        self.seen.add((r.sender, r.seq))
        self.requests.append(r)
        if r.command == skill_request_t.CMD_TASK:
            threading.Thread(target=self.play, args=(r.id,), daemon=True).start()

    def on_sim_control(self, ch, data):
        from handeye import sim_control_t
        m = sim_control_t.decode(data)
        H.ack(self.lc, m, "handeye-plant", ch)
        if (m.sender, m.seq) not in self.seen:
            self.seen.add((m.sender, m.seq))
            self.sim_controls.append(m)

    def truth(self, tool_name, tool_p):
        from handeye import sim_truth_t
        t = sim_truth_t()
        t.utime = int(time.time() * 1e6)
        pts = dict(TARGET)
        other = "tool.br" if tool_name == "tool.bl" else "tool.bl"
        pts[tool_name] = tool_p
        pts[other] = (tool_p[0], tool_p[1] + (90 if other == "tool.br" else -90), tool_p[2])
        t.npoints, t.point_names = len(pts), list(pts)
        t.points_mm = [list(p) for p in pts.values()]
        t.tool_p_mm, t.tool_q = list(tool_p), [1.0, 0, 0, 0]
        t.nlines, t.line_names, t.line_d_mm, t.line_v = 0, [], [], []
        t.cam_c_mm, t.cam_q = [[0.0] * 3] * 2, [[1.0, 0, 0, 0]] * 2
        t.cam_fx_px = t.cam_fy_px = t.cam_cx_px = t.cam_cy_px = [1.0, 1.0]
        self.lc.publish(channels.SIM_TRUTH, t.encode())

    def play(self, req_id):
        from handeye import status_t as S
        import test_system_requests as R
        for rep in (1, 2):
            for k, (name, tool, where, _e) in enumerate(PLAN):
                for state in (S.STATE_RUNNING, S.STATE_RUNNING, S.STATE_CONVERGED):
                    self.truth(tool, where)
                    time.sleep(0.02)
                    self.lc.publish(channels.STATUS, R.status(
                        req_id, state, k, len(PLAN), name,
                        msg=f"task 'square' rep {rep}/2 step {k + 1}/4 '{name}'"))
                    time.sleep(0.03)
        self.lc.publish(channels.STATUS, R.status(req_id, self.final_state, 3, len(PLAN),
                                                   "touch_left"))

    def close(self):
        self.stop.set()
        self.t.join()


class Stations(unittest.TestCase):
    def run_task(self, final_state):
        import lcm
        fs = FakeSystem(final_state)
        lc = lcm.LCM(H.url(PORT))
        try:
            tr = demo.TaskRun(lc, "", "task square\n", 20.0, 3.0, bump=True, bump_camera=1)
            code, msg, acked = tr.run()
        finally:
            fs.close()
        return tr, code, msg, acked, fs

    def test_system__stations_measured_on_sim_truth(self):
        from handeye import skill_request_t as R
        from handeye import status_t as S
        tr, code, msg, acked, fs = self.run_task(S.STATE_DONE)
        self.assertEqual(code, 0, msg)
        self.assertTrue(acked)
        self.assertEqual(len(tr.stations), 8, tr.stations)
        for i, st in enumerate(tr.stations):
            name, tool, _w, err = PLAN[i % 4]
            self.assertEqual(st["name"], name)
            self.assertAlmostEqual(st["true_error_mm"], err, places=6, msg=name)
            self.assertIn(tool, st["measured"])
            self.assertGreater(st["move_time_s"], 0.0, tr.stations)
            self.assertLess(st["move_time_s"], 2.0)
        self.assertEqual(tr.latency[0], 12.5)
        self.assertEqual(tr.total, 8)
        self.assertEqual(tr.bumped_at, 4, "bumped after half of 2 x 4 stations")
        self.assertEqual([r.command for r in fs.requests], [R.CMD_TASK])
        from handeye import sim_control_t as C
        self.assertEqual([m.command for m in fs.sim_controls], [C.CMD_MOVE_CAMERA])

    def test_system__task_not_done_is_not_completed(self):
        from handeye import skill_request_t as R
        from handeye import status_t as S
        tr, code, msg, acked, fs = self.run_task(S.STATE_FAILED)
        self.assertEqual(code, 1)
        self.assertIn("FAILED", msg)
        self.assertEqual([r.command for r in fs.requests], [R.CMD_TASK, R.CMD_STOP])

    def test_system__unknown_step_uses_closest_corners(self):
        pts = dict(TARGET, **{"tool.bl": (350.0, 45.0, 147.0), "tool.br": (350, 135, 147)})
        err, what = demo.station_error(pts, "somewhere")
        self.assertAlmostEqual(err, 3.0)
        self.assertEqual(what, "closest tool and target corners")
        err, what = demo.station_error(pts, "back_touch_right")
        self.assertAlmostEqual(err, 3.0)
        self.assertEqual(what, "tool.bl to target.tr")
        self.assertIsNone(demo.station_error({}, "touch_right")[0])
        self.assertFalse(demo.judged_station("above_right", "tool.bl to target.sp"))
        self.assertTrue(demo.judged_station("back_touch_right", "tool.bl to target.tr"))
        self.assertTrue(demo.judged_station("somewhere", "closest tool and target corners"))
        self.assertAlmostEqual(demo.percentile([1, 2, 3, 4], 50), 2.5)
        self.assertIsNone(demo.percentile([], 99))
        self.assertTrue(math.isclose(demo.percentile(list(range(101)), 99), 99.0))

    def test_system__above_station_goal_built_in_the_true_images(self):
        """An 'above' station's goal is the setpoint target.sp (d1 = -0.5, d2 = 1) built in the
        true cameras' images of the true target corners and triangulated: a tool corner placed
        there measures 0 and one 1 mm off along x measures 1 mm; without the true cameras the
        3-D approximation is used and says so."""
        import numpy as np
        from hetools import cameras, corner, geom
        rig = [r[:6] for r in corner.rig_of(cameras.nominal(os.path.join(H.ROOT, "config",
                                                                         "cameras.ini")))]
        pts = dict(TARGET)
        goal = corner.true_setpoint(np.asarray(pts["target.tl"]), np.asarray(pts["target.tr"]),
                                    (-0.5, 1.0), rig)
        self.assertIsNotNone(goal)
        for off, want in ((0.0, 0.0), (1.0, 1.0)):
            pts["tool.bl"] = tuple(np.asarray(goal) + [off, 0.0, 0.0])
            err, what = demo.station_error(pts, "above_right", rig)
            self.assertAlmostEqual(err, want, places=6)
            self.assertEqual(what, "tool.bl to target.sp (d1 -0.5, d2 1) in the true images")
        # the goal projects onto the setpoint in each camera (Figure 6's construction) up to
        # the construction's stereo residual: the two images' setpoints are not one 3-D point
        # (here about 1 px, across the baseline), and the triangulation splits the difference
        for R, c, fx, fy, cx, cy in rig:
            a = geom.project(R, c, fx, fy, cx, cy, pts["target.tl"])
            b = geom.project(R, c, fx, fy, cx, cy, pts["target.tr"])
            g = geom.project(R, c, fx, fy, cx, cy, goal)
            ex, ey = b[0] - a[0], b[1] - a[1]
            off = math.hypot(g[0] - (a[0] + ex + 0.5 * ey), g[1] - (a[1] + ey - 0.5 * ex))
            self.assertLess(off, 1.5, "reprojection of the goal off the setpoint, px")
        err, what = demo.station_error(pts, "above_right")
        self.assertIn("(approximate)", what)


if __name__ == "__main__":
    unittest.main(verbosity=2)
