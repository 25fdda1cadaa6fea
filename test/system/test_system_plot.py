#!/usr/bin/env python3
"""tools/handeye plot draws the four figures from a small log this test writes itself (lcm
EventLog), reads the values back right (plots.json), and tolerates missing channels with a
clear note. No network."""
import json
import os
import unittest

import helpers as H
from hetools import channels

PNG = b"\x89PNG\r\n\x1a\n"
T0 = 1_700_000_000_000_000


def write_log(path, with_motion=True):
    import lcm
    from handeye import arm_state_t, heartbeat_t, sim_truth_t, status_t, twist_t
    log = lcm.EventLog(path, "w", overwrite=True)
    n = 0
    for k in range(100):                      # 5 s at 20 Hz: a square in y/z at x = 350
        t = T0 + k * 50_000
        side, f = divmod(k, 25)
        f /= 25.0
        y, z = [(-40 + 80 * f, 100), (40, 100 + 60 * f), (40 - 80 * f, 160),
                (-40, 160 - 60 * f)][side]
        hb = heartbeat_t()
        hb.utime, hb.seq, hb.process, hb.pid, hb.detail, hb.ncounters = t, k, "p", 1, "", 0
        log.write_event(t, channels.HEARTBEAT, hb.encode())
        n += 1
        if not with_motion:
            continue
        a = arm_state_t()
        a.utime, a.seq, a.njoints = t, k, 0
        a.tool_p_mm = [350.0, y, z]
        a.tool_q = [1.0, 0, 0, 0]
        a.tool_v_mmps = [0.0, 64.0, 0.0]
        a.tool_w_radps = [0.0, 0.0, 0.01]
        log.write_event(t, channels.ARM_STATE, a.encode())
        tw = twist_t()
        tw.utime, tw.seq, tw.image_utime, tw.mode = t, k, t, 1
        tw.v_mmps = [0.0, 30.0, 40.0]         # |u| = 50
        tw.w_radps = [0.0, 0.0, 0.0]
        tw.a_mm = [350.0, y, z]
        tw.granularity_s = 0.0
        log.write_event(t + 1000, channels.TWIST, tw.encode())
        s = status_t()
        s.utime, s.seq, s.request_id, s.state = t, k, 7, 1
        s.step, s.nsteps, s.step_name = side, 4, f"side{side}"
        s.nerror, s.error = 3, [0.01 * (1 - f), 0.0, 0.0]
        s.error_norm = 0.01 * (1 - f) + 1e-4
        s.error_px = 10 * (1 - f)
        s.npoints = s.nlines = 0
        s.message = ""
        log.write_event(t + 2000, channels.STATUS, s.encode())
        tr = sim_truth_t()
        tr.utime, tr.seq, tr.image_seq = t, k, k
        tr.tool_p_mm = [351.0, y, z]
        tr.tool_q = [1.0, 0, 0, 0]
        gap = 5.0 - 4.5 * f                   # closest corners: 5 mm down to 0.5 mm per side
        names = ["tool.bl", "tool.br", "tool.tl", "tool.tr",
                 "target.bl", "target.br", "target.tl", "target.tr"]
        pts = [[351, y - 45, z - 47], [351, y + 45, z - 47], [351, y - 45, z + 47],
               [351, y + 45, z + 47],
               [350, -45, 50], [350, 45, 50], [350, -45, 144], [350 + gap, 45, 144 + 200]]
        # put target.tr exactly `gap` from tool.bl
        pts[7] = [pts[0][0] + gap, pts[0][1], pts[0][2]]
        tr.npoints, tr.point_names, tr.points_mm = len(names), names, pts
        tr.nlines, tr.line_names, tr.line_d_mm, tr.line_v = 0, [], [], []
        tr.cam_c_mm = [[1000, -125, 200], [1000, 125, 200]]
        tr.cam_q = [[1, 0, 0, 0], [1, 0, 0, 0]]
        tr.cam_fx_px = tr.cam_fy_px = [1000.0, 700.0]
        tr.cam_cx_px = tr.cam_cy_px = [319.5, 319.5]
        log.write_event(t + 3000, channels.SIM_TRUTH, tr.encode())
    if with_motion:
        log.write_event(T0 + 6_000_000, channels.STATUS, b"garbage")
    log.close()
    return n


class Plot(unittest.TestCase):
    def check_pngs(self, out):
        for f in ("path.png", "motion.png", "error.png", "truth.png"):
            p = os.path.join(out, f)
            self.assertTrue(os.path.isfile(p), p)
            with open(p, "rb") as fh:
                self.assertEqual(fh.read(8), PNG, p)
            self.assertGreater(os.path.getsize(p), 10_000, p)

    def test_system__plot_figures_from_a_log(self):
        d = H.tmpdir("plot")
        log = os.path.join(d, "square.lcmlog")
        write_log(log)
        out = os.path.join(d, "figs")
        r = H.handeye("plot", log, "-o", out)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.check_pngs(out)
        with open(os.path.join(out, "plots.json")) as f:
            s = json.load(f)
        self.assertEqual(s["counts"][channels.ARM_STATE], 100)
        self.assertEqual(s["counts"][channels.STATUS], 101)
        self.assertEqual(s["counts"][channels.SIM_TRUTH], 100)
        self.assertEqual(s["arm_tool_range_mm"][0], [350.0, 350.0])
        self.assertAlmostEqual(s["arm_tool_range_mm"][1][0], -40.0)
        self.assertAlmostEqual(s["arm_tool_range_mm"][1][1], 40.0)
        self.assertAlmostEqual(s["arm_tool_range_mm"][2][0], 100.0)
        self.assertAlmostEqual(s["arm_tool_range_mm"][2][1], 160.0)
        self.assertEqual(s["truth_tool_range_mm"][0], [351.0, 351.0])
        self.assertAlmostEqual(s["twist_speed_max_mmps"], 50.0)
        self.assertAlmostEqual(s["closest_corners_min_mm"], 5.0 - 4.5 * 24 / 25, places=6)
        self.assertAlmostEqual(s["time_span_s"], 99 * 0.05 + 0.003, places=6)
        self.assertEqual(s["notes"], ["1 HANDEYE_STATUS messages did not decode (skipped)"])
        self.assertIn("1 HANDEYE_STATUS messages did not decode", r.stdout)

    def test_system__plot_missing_channels_noted(self):
        d = H.tmpdir("plotempty")
        log = os.path.join(d, "hb.lcmlog")
        write_log(log, with_motion=False)
        r = H.handeye("plot", log)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        out = os.path.join(d, "hb.plots")
        self.check_pngs(out)
        for ch in ("ARM_STATE", "TWIST", "STATUS", "SIM_TRUTH"):
            self.assertIn(f"note: no HANDEYE_{ch} messages in this log", r.stdout)
        with open(os.path.join(out, "plots.json")) as f:
            s = json.load(f)
        self.assertIsNone(s["arm_tool_range_mm"])
        self.assertEqual(s["counts"], {channels.HEARTBEAT: 100})

    def test_system__plot_rejects_a_non_log(self):
        d = H.tmpdir("plotbad")
        p = os.path.join(d, "x.lcmlog")
        with open(p, "wb") as f:
            f.write(os.urandom(64))
        r = H.handeye("plot", p)
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("handeye plot:", r.stderr)
        r = H.handeye("plot", os.path.join(d, "missing.lcmlog"))
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("no such file", r.stderr)


if __name__ == "__main__":
    unittest.main(verbosity=2)
