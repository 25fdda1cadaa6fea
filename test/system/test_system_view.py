#!/usr/bin/env python3
"""The operator's window (handeye-view) under Xvfb, with the real handeye-plant rendering the
default scene (udpm ttl=0, bus port 7830, images on 7831). The test plays the tracker and the
daemon: it publishes FEATURES at the TRUE projections of the scene's corners (SIM_TRUTH) and
answers commands with ack_t.
(a) --snapshot: both images are in the PNG, and every feature is drawn where it was tracked in
    its state's colour (ok green, weak yellow, lost red at its last position; a setpoint; a line).
(b) a click (xdotool) 3 px off tool.bl gives a CMD_INIT_CORNER at the true corner (< 0.5 px),
    Enter sends the proposed corner of camera 1 (< 0.5 px); 'h' sends SKILL_HOLD with the first
    tool corner; a command nobody answers is republished with backoff, then given up in 3 s."""
import math
import os
import signal
import subprocess
import time
import unittest

import helpers as H
from hetools import channels

PORT, IMAGES_PORT = 7830, 7831
VIEW = os.path.join(H.BUILD, "bin", "handeye-view")
XVFB = ["xvfb-run", "-a", "-s", "-screen 0 1920x1080x24"]

from handeye import (ack_t, feature_t, features_t, sim_truth_t, skill_request_t,  # noqa: E402
                     status_t, tracker_command_t)
from hetools import init_tracker  # noqa: E402
import lcm  # noqa: E402


class Lab:
    """The bus as the tracker and daemon would see it, served from the test's own thread."""

    def __init__(self):
        self.lc = lcm.LCM(H.url(PORT))
        self.truth = None
        self.commands, self.skills = [], []
        self.ack_tracker = self.ack_daemon = True
        self.lost_br = False
        self.seq = 0
        self.next_pub = 0.0
        self.lc.subscribe(channels.SIM_TRUTH, self.on_truth)
        self.lc.subscribe(channels.TRACKER_COMMAND, self.on_command)
        self.lc.subscribe(channels.SKILL, self.on_skill)

    def on_truth(self, ch, data):
        self.truth = sim_truth_t.decode(data)

    def ack(self, m, process, channel):
        a = ack_t()
        a.utime, a.process, a.channel = int(time.time() * 1e6), process, channel
        a.sender, a.seq, a.result, a.message = m.sender, m.seq, ack_t.RESULT_APPLIED, ""
        self.lc.publish(channels.ACK, a.encode())

    def on_command(self, ch, data):
        m = tracker_command_t.decode(data)
        self.commands.append((time.monotonic(), m))
        if self.ack_tracker:
            self.ack(m, "handeye-tracker", channels.TRACKER_COMMAND)

    def on_skill(self, ch, data):
        m = skill_request_t.decode(data)
        self.skills.append((time.monotonic(), m))
        if self.ack_daemon:
            self.ack(m, "handeyed", channels.SKILL)

    def uv(self, name):
        pts = dict(zip(self.truth.point_names, self.truth.points_mm))
        return [init_tracker.project(self.truth, c, pts[name]) for c in (0, 1)]

    def features(self):
        """tl ok, tr weak, br ok then lost, tool.bl ok, target.sp (a setpoint) between tl and tr,
        target.left (a line, tl -> bl)."""
        m = features_t()
        m.utime, m.seq = int(time.time() * 1e6), self.seq
        fs = []

        def point(name, status, uv):
            f = feature_t()
            f.name, f.kind = name, feature_t.KIND_POINT
            f.status = [status, status]
            lost = status == feature_t.STATUS_LOST
            f.u_px = [0.0 if lost else uv[c][0] for c in (0, 1)]
            f.v_px = [0.0 if lost else uv[c][1] for c in (0, 1)]
            f.nx, f.ny, f.d_px, f.sigma_px = [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.05, 0.05]
            fs.append(f)
        tl, tr, bl = self.uv("target.tl"), self.uv("target.tr"), self.uv("target.bl")
        point("target.tl", feature_t.STATUS_OK, tl)
        point("target.tr", feature_t.STATUS_WEAK, tr)
        point("target.br", feature_t.STATUS_LOST if self.lost_br else feature_t.STATUS_OK,
              self.uv("target.br"))
        point("tool.bl", feature_t.STATUS_OK, self.uv("tool.bl"))
        point("target.sp", feature_t.STATUS_OK,
              [((tl[c][0] + tr[c][0]) / 2, (tl[c][1] + tr[c][1]) / 2) for c in (0, 1)])
        f = feature_t()
        f.name, f.kind, f.status = "target.left", feature_t.KIND_LINE, [0, 0]
        f.u_px, f.v_px, f.nx, f.ny, f.d_px = [], [], [], [], []
        for c in (0, 1):
            th = math.atan2(bl[c][1] - tl[c][1], bl[c][0] - tl[c][0])
            nx, ny = math.cos(th + math.pi / 2), math.sin(th + math.pi / 2)
            f.u_px.append(tl[c][0]), f.v_px.append(tl[c][1]), f.nx.append(nx), f.ny.append(ny)
            f.d_px.append(nx * tl[c][0] + ny * tl[c][1])
        f.sigma_px = [0.05, 0.05]
        f.cmd_sender, f.cmd_seq = "", 0
        fs.append(f)
        m.nfeatures, m.features = len(fs), fs
        return m

    def status(self):
        """The daemon running the position skill: S = tool.bl onto P = target.tl."""
        m = status_t()
        m.utime, m.seq, m.state = int(time.time() * 1e6), self.seq, status_t.STATE_RUNNING
        m.skill, m.step, m.nsteps, m.step_name = skill_request_t.SKILL_POSITION, 0, 1, "touch"
        m.nerror, m.error, m.error_norm, m.error_px = 2, [0.01, -0.02], 0.0224, 3.2
        m.npoints, m.point_names = 2, ["target.tl", "tool.bl"]
        m.points_mm = [[350.0, -45.0, 144.0], [350.0, 75.0, 184.0]]
        m.missing, m.message = "", "touch: running"
        return m

    def serve(self, seconds, until=None):
        """Handles the bus; publishes FEATURES and STATUS at 10 Hz once SIM_TRUTH came."""
        return H.serve(self.lc, seconds, until, self.publish_due)

    def publish_due(self):
        if self.truth is not None and time.monotonic() >= self.next_pub:
            self.seq += 1
            self.lc.publish(channels.FEATURES, self.features().encode())
            self.lc.publish(channels.STATUS, self.status().encode())
            self.next_pub = time.monotonic() + 0.1


def start_view(d, name, *extra):
    """handeye-view under xvfb-run; the display and its authority are written to d/name.env."""
    envf, logf = os.path.join(d, name + ".env"), os.path.join(d, name + ".log")
    cmd = " ".join([f'echo "$DISPLAY $XAUTHORITY" > {envf};', "exec", VIEW, "--lcm-url",
                    f"'{H.url(PORT)}'", "--images-url", f"'{H.url(IMAGES_PORT)}'"] + list(extra))
    log = open(logf, "w")
    p = subprocess.Popen(XVFB + ["sh", "-c", cmd], stdout=log, stderr=subprocess.STDOUT,
                         cwd=H.ROOT, env=H.env(), start_new_session=True)
    log.close()
    return p, envf, logf


def layout(log):
    """(header, camera 1 x) from the view's 'window WxH: camera 0 at (0, 22), camera 1 at ...'."""
    import re
    m = re.search(r"camera 0 at \((\d+), (\d+)\), camera 1 at \((\d+), (\d+)\)", H.text(log))
    return (int(m.group(2)), int(m.group(3))) if m else None


def png_rgb(path):
    import matplotlib.image as mpimg
    return (mpimg.imread(path)[:, :, :3] * 255).round().astype(int)


class View(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.d = H.tmpdir("view")
        cls.plant = H.start_plant(cls.d, PORT, IMAGES_PORT)
        cls.addClassCleanup(H.stop_group, cls.plant)   # also when the rest of the set-up fails
        cls.lab = Lab()
        if not cls.lab.serve(10, until=lambda: cls.lab.truth is not None):
            raise AssertionError("no HANDEYE_SIM_TRUTH from handeye-plant: " +
                                 H.text(os.path.join(cls.d, "plant.log"))[-2000:])

    def win(self, cam, u, v, hdr, x1):
        return ((x1 if cam else 0) + u, hdr + v)

    def test_view__snapshot_shows_both_images_and_the_features(self):
        lab = self.lab
        png = os.path.join(self.d, "snapshot.png")
        p, _, logf = start_view(self.d, "snap", "--snapshot", png, "--snapshot-after", "2.5",
                                "--timeout", "40")
        try:
            lab.lost_br = False
            self.assertTrue(lab.serve(30, until=lambda: layout(logf) is not None), H.text(logf))
            lab.serve(0.8)                      # target.br ok for a while, then lost
            lab.lost_br = True
            lab.serve(40, until=lambda: p.poll() is not None)
            self.assertEqual(p.wait(5), 0, H.text(logf))
        finally:
            H.stop_group(p)
        img = png_rgb(png)
        hdr, x1 = layout(logf)
        self.assertEqual(img.shape[:2], (hdr + 480 + 44, 2 * 640 + 4))

        def near(cam, u, v, colour, r=1):
            x, y = self.win(cam, u, v, hdr, x1)
            x, y = round(x), round(y)
            blk = img[y - r:y + r + 1, x - r:x + r + 1].reshape(-1, 3)
            return any(tuple(c) == colour for c in blk)
        green, yellow, red, magenta = (0, 255, 0), (255, 255, 0), (255, 0, 0), (255, 0, 255)
        want = {"target.tl": green, "target.tr": yellow, "target.br": red, "tool.bl": green}
        for cam in (0, 1):
            for name, colour in want.items():
                u, v = lab.uv(name)[cam]
                for du, dv in ((6, 0), (-6, 0), (0, 6), (0, -6)):   # the ring round the point
                    self.assertTrue(near(cam, u + du, v + dv, colour),
                                    f"{name} camera {cam}: no {colour} at ({u + du:.1f}, {v + dv:.1f})")
                self.assertFalse(near(cam, u + 12, v + 12, colour, r=0), f"{name} camera {cam}")
            for name in ("target.tl", "tool.bl"):                     # the skill's roles
                u, v = lab.uv(name)[cam]
                self.assertTrue(near(cam, u, v + 11, magenta) and near(cam, u - 11, v, magenta),
                                f"role {name} camera {cam}")
            tl, tr, bl = (lab.uv(n)[cam] for n in ("target.tl", "target.tr", "target.bl"))
            sp = ((tl[0] + tr[0]) / 2, (tl[1] + tr[1]) / 2)
            self.assertTrue(near(cam, sp[0] + 6, sp[1], green), f"target.sp camera {cam}")
            mid = ((tl[0] + bl[0]) / 2, (tl[1] + bl[1]) / 2)
            self.assertTrue(near(cam, mid[0], mid[1], green), f"target.left camera {cam}")
            # the images themselves: the target's face bright, the background dark, grey
            c = [sum(lab.uv(f"target.{k}")[cam][i] for k in ("tl", "tr", "bl", "br")) / 4
                 for i in (0, 1)]
            x, y = (round(q) for q in self.win(cam, c[0], c[1] + 20, hdr, x1))
            self.assertTrue(all(180 <= img[y, x][i] <= 240 for i in range(3)), img[y, x])
            x, y = (round(q) for q in self.win(cam, 30, 300, hdr, x1))
            self.assertTrue(all(20 <= img[y, x][i] <= 70 for i in range(3)), img[y, x])
            self.assertEqual(len(set(img[y, x])), 1)

    def xdo(self, envf, *args):
        disp, auth = H.text(envf).split()
        e = dict(os.environ, DISPLAY=disp, XAUTHORITY=auth)
        return subprocess.run(["xdotool"] + list(args), env=e, capture_output=True, text=True,
                              timeout=20)

    def test_view__click_places_the_corner_and_commands_are_acknowledged(self):
        lab = self.lab
        lab.lost_br, lab.ack_tracker, lab.ack_daemon = False, True, True
        p, envf, logf = start_view(self.d, "click")
        try:
            self.assertTrue(lab.serve(30, until=lambda: layout(logf) is not None), H.text(logf))
            hdr, x1 = layout(logf)
            r = self.xdo(envf, "search", "--sync", "--onlyvisible", "--name", "^handeye-view$")
            wid = r.stdout.split()[-1] if r.stdout.split() else None
            self.assertTrue(wid, r.stderr)
            (u0, v0), (u1, v1) = lab.uv("tool.bl")
            x, y = self.win(0, u0 + 3, v0 - 2, hdr, x1)
            n0 = len(lab.commands)
            self.xdo(envf, "mousemove", "--window", wid, str(round(x)), str(round(y)), "click", "1")
            self.assertTrue(lab.serve(5, until=lambda: len(lab.commands) > n0), H.text(logf))
            m = lab.commands[n0][1]
            self.assertEqual((m.command, m.name, m.camera),
                             (tracker_command_t.CMD_INIT_CORNER, "tool.bl", 0))
            err = math.hypot(m.x_px[0] - u0, m.y_px[0] - v0)
            print(f"click 3.6 px off tool.bl: placed {err:.3f} px from the true corner")
            self.assertLess(err, 0.5)
            self.assertTrue(m.sender.startswith("handeye-view:") and m.seq > 0)
            # Enter: the proposed corner in camera 1
            self.xdo(envf, "windowfocus", wid)
            self.xdo(envf, "key", "Return")
            self.assertTrue(lab.serve(5, until=lambda: any(
                c.camera == 1 for _, c in lab.commands[n0:])), H.text(logf))
            m1 = [c for _, c in lab.commands[n0:] if c.camera == 1][0]
            err1 = math.hypot(m1.x_px[0] - u1, m1.y_px[0] - v1)
            print(f"proposed tool.bl in camera 1: {err1:.3f} px from the true corner")
            self.assertEqual(m1.name, "tool.bl")
            self.assertLess(err1, 0.5)
            self.assertGreater(m1.seq, m.seq)
            lab.serve(0.5)
            self.assertEqual(len({c.seq for _, c in lab.commands[n0:]}), 2)   # acked: no repeats
            self.assertIn("applied CMD_INIT_CORNER tool.bl camera 1", H.text(logf))
            # h: hold on the first tool corner of the config (config/tracker.ini: tool.tl)
            self.xdo(envf, "key", "h")
            self.assertTrue(lab.serve(5, until=lambda: lab.skills), H.text(logf))
            h = lab.skills[-1][1]
            self.assertEqual((h.command, h.skill, h.s), (skill_request_t.CMD_SKILL,
                                                         skill_request_t.SKILL_HOLD, "tool.tl"))
            self.assertTrue(h.id > 0 and h.seq > m1.seq)
            # s: stop, and nobody answers: republished with backoff, given up within 3 s
            lab.ack_daemon = False
            ns = len(lab.skills)
            self.xdo(envf, "key", "s")
            lab.serve(4.0)
            stops = [(t, c) for t, c in lab.skills[ns:] if c.command == skill_request_t.CMD_STOP]
            self.assertGreaterEqual(len(stops), 6, len(stops))
            self.assertEqual(len({c.seq for _, c in stops}), 1)
            gaps = [b[0] - a[0] for a, b in zip(stops, stops[1:])]
            self.assertLess(gaps[0], 0.25)
            self.assertLess(max(gaps), 0.8)
            self.assertLess(stops[-1][0] - stops[0][0], 3.1)
            self.assertIn("no answer from handeyed to stop", H.text(logf))
            # garbage on every channel it reads: counted and logged, the window goes on
            other = tracker_command_t()             # another type on HANDEYE_ACK
            for ch, data in ((channels.FEATURES, b"\x00" * 7), (channels.STATUS, os.urandom(300)),
                             (channels.ACK, lab.features().encode()),
                             (channels.FEATURES, lab.features().encode()[:-5])):
                lab.lc.publish(ch, data)
            lab.lc.publish(channels.ACK, other.encode())
            lab.serve(1.0)
            self.assertIsNone(p.poll(), H.text(logf))
            for ch in ("FEATURES", "STATUS", "ACK"):
                self.assertIn(f"bad HANDEYE_{ch} message", H.text(logf))
            self.xdo(envf, "key", "q")
            self.assertEqual(p.wait(10), 0, H.text(logf))
        finally:
            H.stop_group(p)


if __name__ == "__main__":
    unittest.main(verbosity=2)
