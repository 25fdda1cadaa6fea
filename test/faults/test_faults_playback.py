#!/usr/bin/env python3
"""Log playback: the logs of test/data/ (recorded from this system by
'tools/handeye record-testdata') replayed deterministically into the real processes, their
outputs compared with what the live processes published when the logs were recorded.

* Tracker: 'handeye-tracker --replay IN OUT' on test/data/tracker.lcmlog.gz (the corners
  re-placed while the arm moves, then 8 stereo frames, and the live tracker's FEATURES of each):
  one FEATURES per frame, with the recorded frames' seq and utime; per feature and camera the
  same status, and for every tracked one u, v within TRACKER_TOL_PX of the recorded values
  (lines: n and d too). The tracker's output depends only on the images and commands and their
  order, which the log keeps: the same binary reproduces them exactly; the
  tolerance covers a build with other floating-point code generation.
* Daemon: 'handeyed --replay IN OUT' on test/data/daemon.lcmlog (config/tasks/point.task:
  FEATURES, ARM_STATE, SKILL as the logger stamped their arrival, and the live daemon's TWIST,
  STATUS and TRACKER_COMMAND), with the recorded
  daemon's settings (testdata.DAEMON_SET). Its clock is the log's: inputs take effect at their
  recorded arrival, one cycle at each recorded cycle time (STATUS utime). Asserts: one TWIST and
  STATUS per recorded cycle, same utimes; the same state sequence, ending DONE; the same
  TRACKER_COMMANDs (the task's setpoint change); for every cycle computed from
  the same frame as the live one (image_utime equal: all but those where a frame arrived within
  the logger's timing jitter of the cycle time, allowed for at most MAX_OTHER_FRAME of them)
  v within DAEMON_TOL_MMPS, w within DAEMON_TOL_RADPS, a within DAEMON_TOL_MM; and two replays give identical
  outputs (deterministic). The live daemon ran the same code on the same inputs, so the
  deviations are at the rounding level; the tolerances leave room for other builds.
No network is used."""
import gzip
import os
import shutil
import subprocess
import unittest

import fhelpers as F
from fhelpers import H

import lcm
from handeye import features_t, status_t, twist_t
from hetools import channels, testdata

DATA = os.path.join(H.ROOT, "test", "data")
TRACKER_TOL_PX = 0.01
DAEMON_TOL_MMPS = 1e-6
DAEMON_TOL_RADPS = 1e-9
DAEMON_TOL_MM = 1e-6         # the centre of rotation a (the estimated tool point)
MAX_OTHER_FRAME = 0.1        # share of cycles that may have used another frame than live


def events(path, channel):
    ev = lcm.EventLog(path, "r")
    out = [e.data for e in ev if e.channel == channel]
    ev.close()
    return out


def run(argv):
    r = subprocess.run(argv, capture_output=True, text=True, env=H.env(), timeout=60)
    if r.returncode != 0:
        raise AssertionError(f"{' '.join(argv)} exited {r.returncode}:\n{r.stderr[-3000:]}")
    return r


class Playback(unittest.TestCase):
    def test_faults__tracker_replay_reproduces_recorded_features(self):
        d = H.tmpdir("faults-playback-trk")
        log = os.path.join(d, "tracker.lcmlog")
        with gzip.open(os.path.join(DATA, "tracker.lcmlog.gz"), "rb") as fi, \
                open(log, "wb") as fo:
            shutil.copyfileobj(fi, fo)
        out = os.path.join(d, "out.lcmlog")
        run([os.path.join(H.BUILD, "bin", "handeye-tracker"), "--replay", log, out])
        rec = [features_t.decode(x) for x in events(log, channels.FEATURES)]
        rep = [features_t.decode(x) for x in events(out, channels.FEATURES)]
        self.assertGreaterEqual(len(rec), 8)
        self.assertEqual([(m.seq, m.utime) for m in rep], [(m.seq, m.utime) for m in rec])
        worst, tracked, lost = 0.0, 0, 0
        for a, b in zip(rec, rep):
            self.assertEqual([f.name for f in a.features], [f.name for f in b.features])
            for fa, fb in zip(a.features, b.features):
                self.assertEqual(list(fa.status), list(fb.status), f"{fa.name} seq {a.seq}")
                for k in (0, 1):
                    if fa.status[k] == F.feature_t.STATUS_LOST:
                        lost += 1
                        continue
                    tracked += 1
                    dev = max(abs(fa.u_px[k] - fb.u_px[k]), abs(fa.v_px[k] - fb.v_px[k]))
                    if fa.kind == F.feature_t.KIND_LINE:
                        dev = max(dev, abs(fa.d_px[k] - fb.d_px[k]),
                                  abs(fa.nx[k] - fb.nx[k]), abs(fa.ny[k] - fb.ny[k]))
                    worst = max(worst, dev)
        print(f"MEASURED playback.tracker_frames {len(rep)}")
        print(f"MEASURED playback.tracker_slots_tracked {tracked} lost {lost}")
        print(f"MEASURED playback.tracker_max_dev_px {worst:.3g}")
        self.assertGreater(tracked, 0.9 * (tracked + lost), "the log is of tracked features")
        self.assertLessEqual(worst, TRACKER_TOL_PX)

    def replay_daemon(self, d, name):
        out = os.path.join(d, name)
        argv = [os.path.join(H.BUILD, "bin", "handeyed"), "--replay",
                os.path.join(DATA, "daemon.lcmlog"), out]
        for s in testdata.DAEMON_SET:
            argv += ["--set", s]
        run(argv)
        return ([twist_t.decode(x) for x in events(out, channels.TWIST)],
                [status_t.decode(x) for x in events(out, channels.STATUS)])

    def test_faults__daemon_replay_reproduces_recorded_twists(self):
        d = H.tmpdir("faults-playback-dmn")
        log = os.path.join(DATA, "daemon.lcmlog")
        rec_tw = [twist_t.decode(x) for x in events(log, channels.TWIST)]
        rec_st = [status_t.decode(x) for x in events(log, channels.STATUS)]
        tw, st = self.replay_daemon(d, "out1.lcmlog")
        tw2, st2 = self.replay_daemon(d, "out2.lcmlog")
        # deterministic: two replays are identical (but for the compute time they report)
        self.assertEqual([x.encode() for x in tw], [x.encode() for x in tw2])
        for a, b in zip(st, st2):
            a.compute_us = b.compute_us = 0.0
        self.assertEqual([x.encode() for x in st], [x.encode() for x in st2])

        self.assertGreater(len(rec_st), 20)
        self.assertEqual([s.utime for s in st], [s.utime for s in rec_st], "one cycle per "
                         "recorded cycle, at its time")
        self.assertEqual([(s.state, s.fault) for s in st], [(s.state, s.fault) for s in rec_st])
        self.assertIn(status_t.STATE_DONE, [s.state for s in st], "the task ran to DONE")
        self.assertEqual([t.utime for t in tw], [t.utime for t in rec_tw])
        # the task's setpoint change, sent to the tracker as live
        from handeye import tracker_command_t
        key = lambda c: (c.command, c.name, c.camera, c.d1, c.d2)  # noqa: E731
        rec_cmd = [key(tracker_command_t.decode(x))
                   for x in events(log, channels.TRACKER_COMMAND)]
        self.assertTrue(rec_cmd)
        self.assertEqual([key(tracker_command_t.decode(x)) for x in
                          events(os.path.join(d, "out1.lcmlog"), channels.TRACKER_COMMAND)],
                         rec_cmd)
        moving = [t for t in rec_tw if any(abs(v) > 1.0 for v in t.v_mmps)]
        self.assertGreater(len(moving), 5, "the log has the arm moving")
        dv = dw = da = 0.0
        other = 0
        for a, b in zip(rec_tw, tw):
            self.assertEqual(a.mode, b.mode)
            if a.image_utime != b.image_utime:
                other += 1
                continue
            dv = max(dv, max(abs(x - y) for x, y in zip(a.v_mmps, b.v_mmps)))
            dw = max(dw, max(abs(x - y) for x, y in zip(a.w_radps, b.w_radps)))
            da = max(da, max(abs(x - y) for x, y in zip(a.a_mm, b.a_mm)))
        print(f"MEASURED playback.daemon_cycles {len(st)} (moving {len(moving)})")
        print(f"MEASURED playback.daemon_other_frame_cycles {other}")
        print(f"MEASURED playback.daemon_max_dv_mmps {dv:.3g}")
        print(f"MEASURED playback.daemon_max_dw_radps {dw:.3g}")
        print(f"MEASURED playback.daemon_max_da_mm {da:.3g}")
        self.assertLessEqual(other, MAX_OTHER_FRAME * len(tw))
        self.assertLessEqual(dv, DAEMON_TOL_MMPS)
        self.assertLessEqual(dw, DAEMON_TOL_RADPS)
        self.assertLessEqual(da, DAEMON_TOL_MM)


if __name__ == "__main__":
    unittest.main(verbosity=2)
