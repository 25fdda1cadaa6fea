"""The demo's score of the online calibration: the daemon's CALIBRATION (the cameras it uses)
against the plant's true cameras (SIM_TRUTH: scoring only; nothing in the control path reads
it).

OnlineScore(lc, prefix, h) subscribes to both on lc (messages are handled wherever lc is);
.summary() is the demo summary's "calibration_online":
  {"enabled", "updates", "rollbacks",
   "cameras": [{"final_translation_error_mm", "final_rotation_error_deg", "drift_mm",
                "drift_deg", "updates", "rollbacks", "rms_px"}, ...],
   "trace": [{"t_s", "updates", "errors": [[mm, deg], [mm, deg]]}, ...], "file"}
with the errors of the last CALIBRATION against the last SIM_TRUTH, and the trace: the error
of every CALIBRATION against the SIM_TRUTH of its time (t_s from the first), thinned to at most
one a second except around a change; "file": the last CALIBRATION as a cameras file (.save).
"""
import math

from hetools import channels, geom


def camera_error(c_mm, R, truth, i):
    """(translation mm, rotation deg) of camera (c_mm, R rows) against SIM_TRUTH's camera i."""
    Rt = geom.quat_matrix(truth.cam_q[i])
    d = math.dist(c_mm, truth.cam_c_mm[i])
    # the angle of R Rt^T: acos((trace - 1) / 2)
    tr = sum(R[a][b] * Rt[a][b] for a in range(3) for b in range(3))
    ang = math.degrees(math.acos(max(-1.0, min(1.0, (tr - 1.0) / 2.0))))
    return d, ang


def rows(flat):
    return [list(flat[3 * a:3 * a + 3]) for a in range(3)]


class OnlineScore:
    def __init__(self, lc, prefix, h):
        self.lc, self.h = lc, h
        self.cal = None
        self.truth = None
        self.trace = []
        self.t0 = None
        self._events = None
        self.subs = [lc.subscribe(channels.name(channels.CALIBRATION, prefix), self._on_cal),
                     lc.subscribe(channels.name(channels.SIM_TRUTH, prefix), self._on_truth)]

    def close(self):
        for s in self.subs:
            self.lc.unsubscribe(s)
        self.subs = []

    def _on_truth(self, ch, data):
        try:
            self.truth = self.h.sim_truth_t.decode(data)
        except Exception:
            pass

    def _on_cal(self, ch, data):
        try:
            m = self.h.calibration_t.decode(data)
        except Exception:
            return
        self.cal = m
        if self.truth is None:
            return
        t = m.utime / 1e6
        if self.t0 is None:
            self.t0 = t
        events = sum(m.updates) + sum(m.rollbacks)
        if self.trace and events == self._events and t - self.t0 - self.trace[-1]["t_s"] < 1.0:
            return
        self._events = events
        self.trace.append({"t_s": round(t - self.t0, 2), "updates": sum(m.updates),
                           "errors": [[round(x, 3) for x in self.errors(m, i)] for i in (0, 1)]})

    def errors(self, m, i):
        return camera_error(list(m.c_mm[i]), rows(list(m.R[i])), self.truth, i)

    def save(self, path):
        """Writes the last CALIBRATION as a cameras file ('tools/handeye calibration save');
        returns path, or None when none came."""
        if self.cal is None:
            return None
        from hetools import calibration
        with open(path, "w") as f:
            f.write(calibration.file_text(self.cal))
        return path

    def summary(self):
        m = self.cal
        if m is None:
            return {"enabled": None, "updates": None, "rollbacks": None, "cameras": [],
                    "trace": self.trace}
        cams = []
        for i in (0, 1):
            d, r = self.errors(m, i) if self.truth is not None else (None, None)
            cams.append({"final_translation_error_mm": None if d is None else round(d, 3),
                         "final_rotation_error_deg": None if r is None else round(r, 3),
                         "drift_mm": round(m.drift_mm[i], 3), "drift_deg": round(m.drift_deg[i], 3),
                         "updates": m.updates[i], "rollbacks": m.rollbacks[i],
                         "rms_px": round(m.rms_px[i], 3)})
        return {"enabled": bool(m.online), "updates": sum(m.updates),
                "rollbacks": sum(m.rollbacks), "cameras": cams, "trace": self.trace}
