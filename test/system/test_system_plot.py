#!/usr/bin/env python3
"""tools/handeye plot draws the four figures from a small log this test writes itself (lcm
EventLog), reads the values back right (plots.json), and tolerates missing channels with a
clear note; the servoed tool corner it draws, triangulated from FEATURES with the daemon's
calibration and taken from SIM_TRUTH, is the known path the log was written from. No
network."""
import json
import math
import os
import unittest

import helpers as H
from hetools import cameras, channels, corner, geom, paths, plot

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


# The corner log: the tool's bottom-left corner moves on a straight line from A to B in 5 s
# (100 frames at 20 Hz) while the position skill servos S = tool.sp (set to d2 = 1, i.e. the
# corner tool.br, by a TRACKER_COMMAND the FEATURES acknowledge) onto P = target.tr.
A, B = (350.0, -40.0, 120.0), (352.0, 40.0, 160.0)
WIDTH = (0.0, 90.0, 0.0)                      # tool.bl -> tool.br
TARGET_TR = (350.0, 45.0, 144.0)
N, DT_US = 100, 50_000
SP_SENDER, SP_SEQ = "handeyed:1", 5


def corner_at(k):
    """tool.bl, tool.br at frame k (W, mm)."""
    f = k / (N - 1)
    bl = [a + f * (b - a) for a, b in zip(A, B)]
    return bl, [x + w for x, w in zip(bl, WIDTH)]


def feature(ft, name, rig, p, cmd=("", 0)):
    f = ft()
    f.name, f.kind, f.status = name, ft.KIND_POINT, [0, 0]
    uv = [geom.project(R, c, i["fx_px"], i["fy_px"], i["cx_px"], i["cy_px"], p)
          for c, R, i in rig]
    f.u_px, f.v_px = [x[0] for x in uv], [x[1] for x in uv]
    f.nx = f.ny = f.d_px = [0.0, 0.0]
    f.sigma_px = [0.05, 0.05]
    f.cmd_sender, f.cmd_seq = cmd
    return f


def set_cameras(log, text):
    """A CMD_SET_CAMERAS of text and handeyed's ACK that it applied it."""
    from handeye import ack_t, skill_request_t
    r = skill_request_t()
    r.utime, r.sender, r.seq, r.id = T0, "handeye-cli:1", 1, 9
    r.command, r.skill = skill_request_t.CMD_SET_CAMERAS, 0
    r.p = r.s = r.t = r.l = r.m = r.x = ""
    r.k1 = r.k2 = r.kd = r.tolerance_px = r.dwell_s = r.timeout_s = 0.0
    r.approach, r.task_text = False, text
    r.move_mm = r.move_rot_rad = [0.0, 0.0, 0.0]
    log.write_event(T0, channels.SKILL, r.encode())
    a = ack_t()
    a.utime, a.process, a.channel, a.sender, a.seq = T0 + 500, "handeyed", channels.SKILL, \
        r.sender, r.seq
    a.result, a.message = ack_t.RESULT_APPLIED, "new calibration in use"
    log.write_event(T0 + 500, channels.ACK, a.encode())


def set_setpoint(log):
    from handeye import tracker_command_t
    c = tracker_command_t()
    c.utime, c.sender, c.seq, c.id = T0 + 1000, SP_SENDER, SP_SEQ, SP_SEQ
    c.command, c.name, c.camera = tracker_command_t.CMD_SET_SETPOINT, "tool.sp", -1
    c.x_px = c.y_px = c.angle_rad = [0.0, 0.0]
    c.d1, c.d2 = 0.0, 1.0
    log.write_event(T0 + 1000, channels.TRACKER_COMMAND, c.encode())


def frame_messages(k, rig, truth_rig):
    """FEATURES, STATUS, TWIST and SIM_TRUTH of frame k (capture time T0 + k DT_US)."""
    from handeye import feature_t, features_t, sim_truth_t, status_t, twist_t
    u = T0 + 10_000 + k * DT_US
    bl, br = corner_at(k)
    fs = features_t()
    fs.utime, fs.seq, fs.process_us = u, k, 100
    fs.features = [feature(feature_t, "tool.sp", rig, br, (SP_SENDER, SP_SEQ)),
                   feature(feature_t, "tool.bl", rig, bl), feature(feature_t, "tool.br", rig, br),
                   feature(feature_t, "target.tr", rig, TARGET_TR)]
    fs.nfeatures = len(fs.features)
    st = status_t()
    st.utime, st.seq, st.image_utime, st.request_id = u + 20_000, k, u, 11
    st.state, st.fault, st.skill = status_t.STATE_RUNNING, 0, 1
    st.step, st.nsteps, st.step_name = 0, 1, "line"
    st.nerror, st.error, st.error_norm, st.error_px, st.cond_j, st.sigma_min = 0, [], 0, 0, 1, 1
    st.npoints, st.point_names, st.points_mm = 2, ["target.tr", "tool.sp"], [TARGET_TR, br]
    st.nlines, st.line_names, st.line_dirs = 0, [], []
    st.twist_v_mmps = st.twist_w_radps = [0.0, 0.0, 0.0]
    st.latency_ms = st.compute_us = 0.0
    st.rejected_features = st.rejected_arm = st.rejected_requests = 0
    st.missing = st.message = ""
    tw = twist_t()
    tw.utime, tw.seq, tw.image_utime, tw.mode = u + 21_000, k, u, twist_t.MODE_DYNAMIC
    # the tool turns about a = B at 0.02 rad/s about z while a moves: the corner's velocity is
    # u + w x (S - a)
    tw.w_radps = [0.0, 0.0, 0.02]
    tw.a_mm = list(B)
    lever = [br[0] - B[0], br[1] - B[1], 0.0]
    v_corner = [(b - a) / ((N - 1) * DT_US / 1e6) for a, b in zip(A, B)]
    tw.v_mmps = [v_corner[0] + 0.02 * lever[1], v_corner[1] - 0.02 * lever[0], v_corner[2]]
    tw.granularity_s = 0.0
    tr = sim_truth_t()
    tr.utime, tr.seq, tr.image_seq = u, k, k
    tr.tool_p_mm, tr.tool_q = [bl[0], bl[1], bl[2] + 47], [1.0, 0, 0, 0]
    tr.point_names = ["tool.bl", "tool.br", "target.tr"]
    tr.points_mm, tr.npoints = [bl, br, list(TARGET_TR)], 3
    tr.nlines, tr.line_names, tr.line_d_mm, tr.line_v = 0, [], [], []
    tr.cam_c_mm = [list(c) for c, _, _ in truth_rig]
    tr.cam_q = [geom.matrix_quat(R) for _, R, _ in truth_rig]
    tr.cam_fx_px = [i["fx_px"] for _, _, i in truth_rig]
    tr.cam_fy_px = [i["fy_px"] for _, _, i in truth_rig]
    tr.cam_cx_px = [i["cx_px"] for _, _, i in truth_rig]
    tr.cam_cy_px = [i["cy_px"] for _, _, i in truth_rig]
    return u, (tr, channels.SIM_TRUTH), (fs, channels.FEATURES), (st, channels.STATUS), \
        (tw, channels.TWIST)


def write_corner_log(path, truth=True, cameras_file=None):
    """The corner log; FEATURES seen by config/cameras.ini's nominal cameras, or by those of
    cameras_file (then sent to the daemon in the log by CMD_SET_CAMERAS). The truth's cameras
    are where the images were taken. Returns the speed of the corner, mm/s."""
    import lcm
    rig = cameras.nominal(cameras_file or paths.DEFAULT_CAMERAS)
    log = lcm.EventLog(path, "w", overwrite=True)
    if cameras_file:
        with open(cameras_file) as f:
            set_cameras(log, f.read())
    set_setpoint(log)
    for k in range(N):
        u, *msgs = frame_messages(k, rig, rig)
        for n, (m, ch) in enumerate(msgs):
            if ch == channels.SIM_TRUTH and not truth:
                continue
            log.write_event(u + 5000 + 100 * n, ch, m.encode())
    log.close()
    return math.dist(A, B) / ((N - 1) * DT_US / 1e6)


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
        self.assertEqual(s["notes"], ["no HANDEYE_FEATURES messages in this log",
                                      "1 HANDEYE_STATUS messages did not decode (skipped)",
                                      "no STATUS names a servoed point: no corner path"])
        self.assertIn("1 HANDEYE_STATUS messages did not decode", r.stdout)
        # no roles, no features: the tool frame's origin, labelled as such
        self.assertIn("tool frame origin, ARM_STATE", s["drawn"]["path.png"])
        self.assertIsNone(s["corner"]["image"])

    def test_system__plot_missing_channels_noted(self):
        d = H.tmpdir("plotempty")
        log = os.path.join(d, "hb.lcmlog")
        write_log(log, with_motion=False)
        r = H.handeye("plot", log)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        out = os.path.join(d, "hb.plots")
        self.check_pngs(out)
        for ch in ("ARM_STATE", "TWIST", "STATUS", "SIM_TRUTH", "FEATURES"):
            self.assertIn(f"note: no HANDEYE_{ch} messages in this log", r.stdout)
        with open(os.path.join(out, "plots.json")) as f:
            s = json.load(f)
        self.assertIsNone(s["arm_tool_range_mm"])
        self.assertEqual(s["counts"], {channels.HEARTBEAT: 100})
        self.assertEqual(s["drawn"]["path.png"], ["note: no servoed corner in this log"] * 2)

    def corner_plot(self, name, args=(), **kw):
        d = H.tmpdir(name)
        log = os.path.join(d, "corner.lcmlog")
        speed = write_corner_log(log, **kw)
        out = os.path.join(d, "figs")
        r = H.handeye("plot", log, "-o", out, *args)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.check_pngs(out)
        with open(os.path.join(out, "plots.json")) as f:
            return log, speed, json.load(f), r

    def assert_range(self, got, points, tol=0.1):
        for k in range(3):
            self.assertAlmostEqual(got[k][0], min(p[k] for p in points), delta=tol)
            self.assertAlmostEqual(got[k][1], max(p[k] for p in points), delta=tol)

    def assert_samples(self, path, truth_of_seq, tol=0.1):
        """Every sample of a corner.Path within tol mm of the known point of its frame."""
        self.assertEqual(len(path), N)
        for seq, p in zip(path.seq, path.p):
            self.assertLess(math.dist(p, truth_of_seq(seq)), tol, f"frame {seq}")

    def test_system__plot_corner_path_from_images_and_truth(self):
        log, speed, s, r = self.corner_plot("plotcorner")
        c = s["corner"]
        self.assertEqual(c["tool_points"], ["tool.sp"])
        self.assertEqual(c["target_points"], ["target.tr"])
        path = [corner_at(k)[1] for k in range(N)]       # tool.sp is tool.br (d2 = 1)
        self.assertEqual(c["image"]["samples"], N)
        self.assertEqual(c["image"]["segments"], 1)
        self.assert_range(c["image"]["range_mm"], path)
        self.assertEqual(c["truth"]["samples"], N)      # the setpoint built from the truth
        self.assert_range(c["truth"]["range_mm"], path)
        self.assertLess(c["image_minus_truth"]["max_mm"], 0.1)
        self.assertEqual(c["image_minus_truth"]["pairs"], N)
        tgt = c["targets_image"]["target.tr"]
        self.assertEqual(len(tgt), 1)
        self.assertLess(math.dist(tgt[0]["mm"], TARGET_TR), 0.1)
        self.assertLess(math.dist(c["targets_truth"]["target.tr"][0]["mm"], TARGET_TR), 1e-9)
        # one station: at its end the corner is |B + width - target.tr| from its target
        goal = math.dist(corner_at(N - 1)[1], TARGET_TR)
        for src in ("stations_image", "stations_truth"):
            self.assertEqual([x["samples"] for x in c[src]], [N])
            self.assertAlmostEqual(c[src][0]["mm"], goal, delta=0.1)
        self.assertAlmostEqual(c["commanded_speed_max_mmps"], speed, delta=0.01)
        self.assertAlmostEqual(c["image"]["speed_max_mmps"], speed, delta=0.2)
        self.assertAlmostEqual(c["truth"]["speed_max_mmps"], speed, delta=0.01)
        self.assertEqual([x["from"] for x in c["cameras"]], [paths.DEFAULT_CAMERAS])
        self.assertEqual(s["notes"], ["no HANDEYE_ARM_STATE messages in this log"])
        for label in ("tool.sp, images", "tool.sp, SIM_TRUTH", "targets target.tr, images",
                      "targets target.tr, SIM_TRUTH"):
            self.assertIn(label, s["drawn"]["path.png"])
        for label in ("|u + w x (tool.sp - a)| commanded (TWIST)", "|d tool.sp/dt|, images",
                      "|d tool.sp/dt|, SIM_TRUTH", "x images", "z SIM_TRUTH"):
            self.assertIn(label, s["drawn"]["motion.png"])
        # the series sample by sample
        data, _, _ = plot.read_log(log)
        cp = corner.CornerPaths(data["raw"], paths.DEFAULT_CAMERAS, plot.DEFAULT_TRACKER)
        self.assert_samples(cp.image, lambda k: corner_at(k)[1])
        self.assert_samples(cp.truth, lambda k: corner_at(k)[1], 1e-6)

    def test_system__plot_corner_without_truth(self):
        _, _, s, r = self.corner_plot("plotnotruth", truth=False)
        c = s["corner"]
        self.assertEqual(c["image"]["samples"], N)
        self.assert_range(c["image"]["range_mm"], [corner_at(k)[1] for k in range(N)])
        self.assertIsNone(c["truth"])
        self.assertIsNone(c["image_minus_truth"])
        self.assertIn("note: no HANDEYE_SIM_TRUTH messages in this log", r.stdout)
        self.assertIn("note: no SIM_TRUTH: the corner is drawn from the images only", r.stdout)
        self.assertIn("tool.sp, images", s["drawn"]["path.png"])
        self.assertFalse([x for x in s["drawn"]["path.png"] + s["drawn"]["motion.png"]
                          if "SIM_TRUTH" in x])

    def test_system__plot_setpoint_definition_checked(self):
        """A tracker config whose tool.sp is not what the images show (c1, c2 swapped): the
        images still give the path, the truth of tool.sp is not made up."""
        d = H.tmpdir("plotspdef")
        trk = os.path.join(d, "tracker.ini")
        with open(trk, "w") as f:
            f.write("[feature tool.sp]\ntype = setpoint\nc1 = tool.br\nc2 = tool.bl\n")
        _, _, s, r = self.corner_plot("plotspdef", args=("--tracker-config", trk))
        self.assertEqual(s["corner"]["image"]["samples"], N)
        self.assertIsNone(s["corner"]["truth"])
        self.assertIn("note: tool.sp: the images do not agree with the setpoint definition",
                      r.stdout)

    def test_system__plot_corner_with_the_logged_calibration(self):
        """Images taken by cameras 30 mm and 3 deg away from config/cameras.ini's, which the
        log's CMD_SET_CAMERAS gives the daemon: the corner is triangulated with them (with
        config/cameras.ini it would be millimetres off)."""
        d = H.tmpdir("plotcal")
        cams = os.path.join(d, "cameras-off.ini")
        cameras.perturb(paths.DEFAULT_CAMERAS, cams, 30.0, 3.0, 1.05)
        _, _, s, _ = self.corner_plot("plotcal", cameras_file=cams)
        c = s["corner"]
        self.assertEqual([x["from"] for x in c["cameras"]],
                         [paths.DEFAULT_CAMERAS, "CMD_SET_CAMERAS from handeye-cli:1 seq 1"])
        self.assert_range(c["image"]["range_mm"], [corner_at(k)[1] for k in range(N)])
        self.assertLess(c["image_minus_truth"]["max_mm"], 0.1)
        # the same images with the nominal cameras: far off (the test above can fail)
        data, _, _ = plot.read_log(os.path.join(os.path.dirname(s["log"]), "corner.lcmlog"))
        data["raw"]["ACK"] = []
        cp = corner.CornerPaths(data["raw"], paths.DEFAULT_CAMERAS, plot.DEFAULT_TRACKER)
        self.assertGreater(cp.image_minus_truth()["median_mm"], 5.0)

    def test_system__plot_undistorts_and_triangulates(self):
        """geom.pixel_to_point inverts OpenCV's distortion (k1, k2, p1, p2), and triangulate
        finds the point back from its two images; both refuse what libvs refuses."""
        k = (-0.2, 0.05, 1e-3, -5e-4)
        for x, y in ((0.0, 0.0), (0.2, -0.15), (-0.3, 0.25)):
            r2 = x * x + y * y
            rad = 1 + k[0] * r2 + k[1] * r2 * r2
            xd = x * rad + 2 * k[2] * x * y + k[3] * (r2 + 2 * x * x)
            yd = y * rad + k[2] * (r2 + 2 * y * y) + 2 * k[3] * x * y
            got = geom.pixel_to_point(1000.0, 990.0, 320.0, 240.0, k, 1000 * xd + 320,
                                      990 * yd + 240)
            self.assertAlmostEqual(got[0], x, places=9)
            self.assertAlmostEqual(got[1], y, places=9)
        with self.assertRaises(ValueError):     # radial factor through zero
            geom.pixel_to_point(1.0, 1.0, 0.0, 0.0, (-1.0, 0.0, 0.0, 0.0), 3.0, 3.0)
        rig = [(R, c) for c, R, _ in cameras.nominal(paths.DEFAULT_CAMERAS)]
        P = (340.0, 20.0, 150.0)
        xs = [geom.project(R, c, 1.0, 1.0, 0.0, 0.0, P) for R, c in rig]
        got = geom.triangulate(rig, xs)
        self.assertLess(math.dist(got, P), 1e-9)
        with self.assertRaises(ValueError):     # behind both cameras
            geom.triangulate([(-R, c) for R, c in rig], xs)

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
