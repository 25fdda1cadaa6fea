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


def score(log_path, prefix="", down=DOWN, station_error=None, rig_of=None):
    """{"min_margin", "margin_camera", "stopped", "wrong_way_mm"} of the log (module doc).
    station_error(points, step_name, rig) -> (mm, what): the demo's; rig_of(truth): the true
    cameras (demo.truth_rig)."""
    h = lcmutil.types()
    ch_status = channels.name(channels.STATUS, prefix)
    ch_truth = channels.name(channels.SIM_TRUTH, prefix)
    line_skills = (h.skill_request_t.SKILL_POSE, h.skill_request_t.SKILL_GAMMA)
    min_margin, camera, stopped = None, None, None
    st_last, step, cur, went_down, result = None, None, _Step(), False, None
    for ev in lcm.EventLog(log_path, "r"):
        if ev.channel == ch_status:
            st = h.status_t.decode(ev.data)
            if (st.step, st.step_name, st.request_id) != step:
                step, cur = (st.step, st.step_name, st.request_id), _Step()
                went_down = False
            st_last = st
            if st.state == h.status_t.STATE_FAULT and stopped is None and \
                    st.fault != h.status_t.FAULT_SHUTDOWN:
                stopped = lcmutil.const_names("status_t", "FAULT_").get(st.fault, str(st.fault))
            if st.margin_camera >= 0:
                if min_margin is None or st.margin < min_margin:
                    min_margin, camera = st.margin, st.margin_camera
                if st.margin < down:
                    went_down = True
        elif ev.channel == ch_truth and st_last is not None and st_last.request_id:
            tr = h.sim_truth_t.decode(ev.data)
            d = None
            if st_last.skill in line_skills:
                d = line_error(tr, list(st_last.point_names), list(st_last.line_names))
            if d is None and station_error is not None and st_last.step_name:
                pts = dict(zip(tr.point_names, (tuple(p) for p in tr.points_mm)))
                d, _ = station_error(pts, st_last.step_name, rig_of(tr) if rig_of else None)
            if d is None:
                continue
            cur.best = d if cur.best is None else min(cur.best, d)
            if went_down:
                cur.worst = max(cur.worst, d - cur.best)
                result = max(result or 0.0, cur.worst)
    return {"min_margin": None if min_margin is None else round(min_margin, 4),
            "margin_camera": camera, "stopped": stopped,
            "wrong_way_mm": None if result is None else round(result, 3)}
