"""The demo summary's "stability" entry from a run's LCM log:

  min_margin     the lowest live stability margin the daemon published (STATUS margin with
                 margin_camera >= 0: an estimate), margin_camera its camera
  stopped        the fault that stopped the run (the first STATUS in STATE_FAULT, by name, e.g.
                 "UNSTABLE_CALIBRATION"), or null
  wrong_way_mm   how far the TRUE error of the servoed point grew above its smallest value
                 earlier in the same step, at its worst from the moment the margin first went
                 below `down` (safety.margin_slow's default) to the end of that step (the stop
                 included), mm; null if the margin never went down. The TRUE error is measured
                 from SIM_TRUTH: for the line skills (pose, gamma) the largest distance of the
                 STATUS roles' true P, S from the true L and of T from M; otherwise the
                 demo's station error of the step (station_error)."""
import lcm
import numpy as np

from hetools import channels, lcmutil

DOWN = 0.5


def line_error(truth, points, lines):
    """Largest distance of P, S from L and T from M (W, mm), or None without them in truth."""
    pts = dict(zip(truth.point_names, truth.points_mm))
    lns = dict(zip(truth.line_names, zip(truth.line_d_mm, truth.line_v)))
    if len(points) < 3 or len(lines) < 2 or not all(n in pts for n in points[:3]) or \
            not all(n in lns for n in lines[:2]):
        return None

    def dist(x, line):
        d, v = (np.asarray(a, float) for a in line)
        r = np.asarray(x, float) - d
        v = v / np.linalg.norm(v)
        return float(np.linalg.norm(r - r.dot(v) * v))
    return max(dist(pts[points[0]], lns[lines[0]]), dist(pts[points[1]], lns[lines[0]]),
               dist(pts[points[2]], lns[lines[1]]))


class _Step:
    def __init__(self):
        self.best = None      # smallest true error so far in the step
        self.worst = 0.0      # largest growth above it since the margin went down


class _Scorer:
    """The state of score() over the log's events."""

    def __init__(self, h, down, station_error, rig_of):
        self.h, self.down = h, down
        self.station_error, self.rig_of = station_error, rig_of
        self.line_skills = (h.skill_request_t.SKILL_POSE, h.skill_request_t.SKILL_GAMMA)
        self.min_margin = self.camera = self.stopped = self.result = None
        self.st, self.step, self.cur, self.went_down = None, None, _Step(), False

    def on_status(self, st):
        h = self.h
        if (st.step, st.step_name, st.request_id) != self.step:
            self.step, self.cur, self.went_down = (st.step, st.step_name, st.request_id), _Step(), False
        self.st = st
        if (st.state == h.status_t.STATE_FAULT and self.stopped is None
                and st.fault != h.status_t.FAULT_SHUTDOWN):
            self.stopped = lcmutil.const_names("status_t", "FAULT_").get(st.fault, str(st.fault))
        if st.margin_camera >= 0:
            if self.min_margin is None or st.margin < self.min_margin:
                self.min_margin, self.camera = st.margin, st.margin_camera
            self.went_down = self.went_down or st.margin < self.down

    def true_error(self, tr):
        st = self.st
        d = None
        if st.skill in self.line_skills:
            d = line_error(tr, list(st.point_names), list(st.line_names))
        if d is None and self.station_error is not None and st.step_name:
            pts = dict(zip(tr.point_names, (tuple(p) for p in tr.points_mm)))
            d, _ = self.station_error(pts, st.step_name, self.rig_of(tr) if self.rig_of else None)
        return d

    def on_truth(self, tr):
        if self.st is None or not self.st.request_id:
            return
        d = self.true_error(tr)
        if d is None:
            return
        cur = self.cur
        cur.best = d if cur.best is None else min(cur.best, d)
        if self.went_down:
            cur.worst = max(cur.worst, d - cur.best)
            self.result = max(self.result or 0.0, cur.worst)


def score(log_path, prefix="", down=DOWN, station_error=None, rig_of=None):
    """{"min_margin", "margin_camera", "stopped", "wrong_way_mm"} of the log (module doc).
    station_error(points, step_name, rig) -> (mm, what): the demo's; rig_of(truth): the true
    cameras (demo.truth_rig)."""
    h = lcmutil.types()
    ch_status = channels.name(channels.STATUS, prefix)
    ch_truth = channels.name(channels.SIM_TRUTH, prefix)
    sc = _Scorer(h, down, station_error, rig_of)
    for ev in lcm.EventLog(log_path, "r"):
        if ev.channel == ch_status:
            sc.on_status(h.status_t.decode(ev.data))
        elif ev.channel == ch_truth:
            sc.on_truth(h.sim_truth_t.decode(ev.data))
    return {"min_margin": None if sc.min_margin is None else round(sc.min_margin, 4),
            "margin_camera": sc.camera, "stopped": sc.stopped,
            "wrong_way_mm": None if sc.result is None else round(sc.result, 3)}
