#!/usr/bin/env python3
"""Recorded cameras: 'tools/handeye record-video' and the tracker's image-folder source give the
same FEATURES as the bus. The real handeye-plant renders the default scene (udpm ttl=0, bus port
7824, images on 7825) while the test moves the arm with 10 Hz dynamic twists (25 mm/s, a
closed triangle). The same pairs are recorded twice: by lcm-logger (an LCM log of
HANDEYE_IMAGES) and by record-video (cam0/, cam1/ PNGs and frames.txt). The corners are placed
by the tracker config's init0/init1 lines at the true projections (SIM_TRUTH, the arm at rest in
the first frame). Then
  (a) handeye-tracker --replay LOG OUT with that config, and
  (b) handeye-tracker with source = video on the two folders, publishing FEATURES on the bus,
give the same frames (seq, utime), the same status per feature and camera, and u, v within
0.01 px. Also: record-video's PNGs hold the log's pixels exactly, its frames.txt the log's seq
and utime; its errors (no images, a path that cannot be a folder, a recording in the way) and
--duration, --force."""
import math
import os
import re
import shutil
import signal
import subprocess
import time
import unittest

import helpers as H

PORT, IMAGES_PORT = 7824, 7825
TRACKER = os.path.join(H.BUILD, "bin", "handeye-tracker")
FRAMES = 80                      # 4 s at 20 Hz: 0.4 s at rest, 3 s moving, at rest again
TOL_PX = 0.01                    # as the tracker's log playback (docs/system.md)
# the arm's path: (v_mmps, seconds) at 10 Hz; a closed triangle in the y-z plane, the tool
# staying above the target's top edge and inside both images
MOVES = [((0.0, -25.0, 0.0), 1.0), ((0.0, 12.5, -20.0), 1.0), ((0.0, 12.5, 20.0), 1.0)]

from handeye import feature_t, features_t, sim_truth_t, stereo_image_t, twist_t  # noqa: E402
from hetools import channels, init_tracker, record  # noqa: E402
import lcm  # noqa: E402


class Bus:
    """The test's side of the bus: SIM_TRUTH and FEATURES in, TWIST out."""

    def __init__(self):
        self.lc = lcm.LCM(H.url(PORT))
        self.truths, self.features = [], []
        self.twist_seq = 0
        self.lc.subscribe(channels.SIM_TRUTH, lambda c, d: self.truths.append(
            sim_truth_t.decode(d)))
        self.lc.subscribe(channels.FEATURES, lambda c, d: self.features.append(
            features_t.decode(d)))

    def serve(self, seconds, until=None):
        return H.serve(self.lc, seconds, until)

    def twist(self, mode, v):
        t = twist_t()
        t.utime = int(time.time() * 1e6)
        self.twist_seq += 1
        t.seq, t.image_utime, t.mode = self.twist_seq, 0, mode
        t.v_mmps, t.w_radps, t.a_mm, t.granularity_s = list(v), [0.0] * 3, [0.0] * 3, 0.0
        self.lc.publish(channels.TWIST, t.encode())

    def move(self, moves):
        """Dynamic twists at 10 Hz along moves (inside the 250 ms dead-man), then STOP."""
        for v, seconds in moves:
            for _ in range(round(seconds * 10)):
                self.twist(twist_t.MODE_DYNAMIC, v)
                self.serve(0.1)
        self.twist(twist_t.MODE_STOP, (0.0, 0.0, 0.0))


def record_video(d, name, *args):
    """Starts 'tools/handeye record-video'; stdout and stderr to d/name.out."""
    out = open(os.path.join(d, name + ".out"), "w")
    p = subprocess.Popen([H.HANDEYE, "record-video", "--images-url", H.url(IMAGES_PORT, True)]
                         + list(args), stdout=out, stderr=subprocess.STDOUT, env=H.env(),
                         start_new_session=True)
    out.close()
    return p


def frames_txt(rec):
    """[(seq, utime)] of rec/frames.txt."""
    with open(os.path.join(rec, "frames.txt")) as f:
        return [tuple(int(x) for x in line.split()) for line in f if line.strip()]


def log_images(path):
    """{seq: (utime, event)} of the HANDEYE_IMAGES in an LCM log, in the log's order."""
    out = {}
    for ev in lcm.EventLog(path, "r"):
        if ev.channel == channels.IMAGES:
            m = stereo_image_t.decode(ev.data)
            out[m.seq] = (m.utime, ev)
    return out


def log_features(path):
    return [features_t.decode(ev.data) for ev in lcm.EventLog(path, "r")
            if ev.channel == channels.FEATURES]


def png_pixels(path):
    """(mode, width, height, bytes) of a PNG, read by Pillow (not by the code under test)."""
    from PIL import Image
    with Image.open(path) as im:
        return im.mode, im.width, im.height, im.tobytes()


def tracker_config(d, truth):
    """config/tracker.ini with its cameras file's absolute path and every corner placed
    (init0/init1) at its true projection in the SIM_TRUTH truth."""
    cmds, skipped = init_tracker.corner_commands(truth)
    assert not skipped, skipped
    init = {}
    for m in cmds:
        init.setdefault(m.name, []).append(
            f"init{m.camera} = {m.x_px[0]:.4f} {m.y_px[0]:.4f} "
            f"{math.degrees(m.angle_rad[0]):.4f} {math.degrees(m.angle_rad[1]):.4f}")
    lines = []
    for line in H.text(os.path.join(H.ROOT, "config", "tracker.ini")).splitlines():
        if line.startswith("cameras = cameras.ini"):
            line = "cameras = " + os.path.join(H.ROOT, "config", "cameras.ini")
        lines.append(line)
        sec = re.match(r"\[feature (\S+)\]", line)
        if sec and sec.group(1) in init:
            lines += init.pop(sec.group(1))
    assert not init, f"corners not in config/tracker.ini: {sorted(init)}"
    path = os.path.join(d, "tracker.ini")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    return path, sorted({m.name for m in cmds})


class Video(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.d = H.tmpdir("video")
        cls.plant = H.start_plant(cls.d, PORT, IMAGES_PORT)
        cls.bus = Bus()
        if not cls.bus.serve(10, until=lambda: cls.bus.truths):
            H.stop_group(cls.plant)
            raise AssertionError("no HANDEYE_SIM_TRUTH from handeye-plant: " +
                                 H.text(os.path.join(cls.d, "plant.log"))[-2000:])

    @classmethod
    def tearDownClass(cls):
        H.stop_group(cls.plant)

    def run_video(self, name, *args, timeout=30):
        p = record_video(self.d, name, *args)
        try:
            rc = p.wait(timeout)
        finally:
            H.stop_group(p)
        return rc, H.text(os.path.join(self.d, name + ".out"))

    def test_record_video__errors_duration_and_force(self):
        d = H.tmpdir("video-errors")
        # nothing on that channel: a clear error after --timeout, no recording left
        rc, out = self.run_video("noimages", "--out", os.path.join(d, "none"), "--prefix", "NOPE_",
                                 "--frames", "5", "--timeout", "1")
        self.assertEqual(rc, 1, out)
        self.assertIn("no NOPE_HANDEYE_IMAGES within 1 s on udpm://", out)
        self.assertFalse(os.path.exists(os.path.join(d, "none", "frames.txt")))
        # a folder that cannot be made (under a regular file)
        blocker = os.path.join(d, "file")
        open(blocker, "w").close()
        rc, out = self.run_video("unwritable", "--out", os.path.join(blocker, "rec"),
                                 "--frames", "5")
        self.assertEqual(rc, 1, out)
        self.assertIn(f"record-video: cannot create {os.path.join(blocker, 'rec')}", out)
        # --duration: the pairs captured within 0.5 s of the first (20 Hz: 10, counting lost ones)
        rec = os.path.join(d, "rec")
        rc, out = self.run_video("duration", "--out", rec, "--duration", "0.5")
        self.assertEqual(rc, 0, out)
        fr = frames_txt(rec)
        self.assertEqual(fr[-1][0] - fr[0][0] + 1, 10, fr)
        self.assertLess(fr[-1][1] - fr[0][1], 500000)
        self.assertIn(f"wrote {len(fr)} frames (seq {fr[0][0]}..{fr[-1][0]}", out)
        # a recording in the way: refused, then replaced with --force
        rc, out = self.run_video("inway", "--out", rec, "--frames", "3")
        self.assertEqual(rc, 1, out)
        self.assertIn("already holds a recording", out)
        self.assertEqual(frames_txt(rec), fr)
        rc, out = self.run_video("force", "--out", rec, "--frames", "3", "--force")
        self.assertEqual(rc, 0, out)
        self.assertEqual(len(frames_txt(rec)), 3)
        for cam in ("cam0", "cam1"):
            self.assertEqual(sorted(os.listdir(os.path.join(rec, cam))),
                             ["000000.png", "000001.png", "000002.png"])
        shutil.rmtree(d)

    def record(self, d):
        """lcm-logger and record-video on the same images while the arm moves. Returns
        (the log's {seq: (utime, event)}, frames.txt's [(seq, utime)], record-video's output,
        the last SIM_TRUTH before the first recorded pair)."""
        bus = self.bus
        log_path, rec = os.path.join(d, "images.lcmlog"), os.path.join(d, "rec")
        with open(os.path.join(d, "logger.err"), "w") as err:
            logger = record.start(log_path, H.url(IMAGES_PORT, True), channels=channels.IMAGES,
                                  stderr=err)
        try:
            bus.serve(0.5)
            p = record_video(d, "record", "--out", rec, "--frames", str(FRAMES))
            try:
                def started():
                    try:
                        return len(frames_txt(rec)) >= 8
                    except (OSError, ValueError):
                        return False
                self.assertTrue(bus.serve(15, until=started),
                                H.text(os.path.join(d, "record.out")))
                bus.move(MOVES)
                bus.serve(10, until=lambda: p.poll() is not None)
                self.assertEqual(p.wait(5), 0, H.text(os.path.join(d, "record.out")))
            finally:
                H.stop_group(p)
            bus.serve(0.3)
        finally:
            self.assertIn(record.stop(logger), (0, -signal.SIGINT),
                          H.text(os.path.join(d, "logger.err")))
        fr = frames_txt(rec)
        truth = [t for t in bus.truths if t.utime <= fr[0][1]][-1]
        return log_images(log_path), fr, H.text(os.path.join(d, "record.out")), truth

    def test_video__same_features_as_the_bus(self):
        bus = self.bus
        for attempt in range(3):
            d = H.tmpdir("video-run")
            imgs, fr, out, truth = self.record(d)
            seqs = [s for s, _ in fr]
            between = [s for s in imgs if seqs[0] <= s <= seqs[-1]]
            if between == seqs:
                break
            # a datagram lost by one receiver and not the other: the two recordings differ
            print(f"attempt {attempt + 1}: the log and frames.txt hold other pairs "
                  f"(log {len(between)}, frames.txt {len(seqs)}): recording again")
            bus.serve(1.0)
        else:
            self.fail("three recordings in which the log and record-video saw other pairs")
        rec = os.path.join(d, "rec")
        # record-video: its report, frames.txt = the messages' seq and utime, exact pixels
        lost = seqs[-1] - seqs[0] + 1 - len(seqs)
        self.assertIn(f"wrote {len(fr)} frames (seq {seqs[0]}..{seqs[-1]}", out)
        self.assertIn(f": {lost} lost (seq gaps), 0 rejected", out)
        self.assertEqual(len(fr), FRAMES)
        self.assertGreater(seqs[0], 1)            # recorded mid-run: not numbered from 1
        self.assertEqual([imgs[s][0] for s in seqs], [u for _, u in fr])
        for i, s in enumerate(seqs):
            m = stereo_image_t.decode(imgs[s][1].data)
            for k, cam in enumerate(("cam0", "cam1")):
                im = m.images[k]
                rows = b"".join(im.data[r * im.stride:r * im.stride + im.width]
                                for r in range(im.height))
                self.assertEqual(png_pixels(os.path.join(rec, cam, f"{i:06d}.png")),
                                 ("L", im.width, im.height, rows), f"pair {i} {cam}")
        # the same pairs as a log for --replay (the logger's events, in its order)
        replay_in = os.path.join(d, "replay-in.lcmlog")
        w = lcm.EventLog(replay_in, "w")
        for s in seqs:
            ev = imgs[s][1]
            w.write_event(ev.timestamp, ev.channel, ev.data)
        w.close()
        cfg, corners = tracker_config(d, truth)
        self.assertEqual(len(corners), 8)
        # (a) the bus path, replayed from the log
        replay_out = os.path.join(d, "replay-out.lcmlog")
        r = subprocess.run([TRACKER, "--replay", replay_in, replay_out, "--config", cfg],
                           capture_output=True, text=True, timeout=60, cwd=H.ROOT)
        self.assertEqual(r.returncode, 0, r.stderr)
        fa = log_features(replay_out)
        # (b) the recorded folders through source = video, FEATURES on the bus
        bus.features.clear()
        tlog = os.path.join(d, "tracker-video.log")
        with open(tlog, "w") as f:
            p = subprocess.Popen([TRACKER, "--config", cfg, "--lcm-url", H.url(PORT),
                                  "--set", "tracker.source=video",
                                  "--set", f"tracker.video0={rec}/cam0",
                                  "--set", f"tracker.video1={rec}/cam1",
                                  "--set", "tracker.rate_hz=20"],
                                 stdout=f, stderr=subprocess.STDOUT, cwd=H.ROOT,
                                 start_new_session=True)
        try:
            bus.serve(FRAMES / 20 + 20, until=lambda: p.poll() is not None)
            self.assertEqual(p.wait(5), 0, H.text(tlog))
        finally:
            H.stop_group(p)
        bus.serve(0.5)
        self.assertIn(f"seq and capture time of each pair from {rec}/frames.txt", H.text(tlog))
        fb = list(bus.features)
        # the same frames, stamped with the recording's seq and capture time (the positions
        # alone would not show the stamps: the window search lands on the same edges whatever
        # small difference in prediction the reading clock's stamps make)
        self.assertEqual([f.seq for f in fa], seqs)
        self.assertEqual([f.seq for f in fb], seqs)
        self.assertEqual([f.utime for f in fa], [u for _, u in fr])
        self.assertEqual([f.utime for f in fb], [u for _, u in fr])
        # the same features, status per camera, and positions within TOL_PX
        dev, tracked, slots = 0.0, 0, 0
        u_tool = []
        for a, b in zip(fa, fb):
            self.assertEqual([x.name for x in a.features], [x.name for x in b.features])
            for x, y in zip(a.features, b.features):
                self.assertEqual(list(x.status), list(y.status), f"{x.name} seq {a.seq}")
                for c in (0, 1):
                    dev = max(dev, abs(x.u_px[c] - y.u_px[c]), abs(x.v_px[c] - y.v_px[c]))
                    if x.name in corners:
                        slots += 1
                        tracked += x.status[c] != feature_t.STATUS_LOST
                if x.name == "tool.bl" and x.status[0] != feature_t.STATUS_LOST:
                    u_tool.append(x.u_px[0])
        motion = max(u_tool) - min(u_tool) if u_tool else 0.0
        print(f"MEASURED video.frames {len(fb)}")
        print(f"MEASURED video.max_dev_px {dev:.3g}")
        print(f"MEASURED video.tracked_frac {tracked / slots:.4f}")
        print(f"MEASURED video.tool_motion_px {motion:.1f}")
        self.assertLessEqual(dev, TOL_PX)
        # what was compared is tracking: the corners held, the tool moved across the image
        self.assertGreaterEqual(tracked / slots, 0.95)
        self.assertGreater(motion, 10.0)
        shutil.rmtree(d)                          # ~130 MB of images and logs


if __name__ == "__main__":
    unittest.main(verbosity=2)
