"""The servoed tool corner of a log and its target points, from the images and from the truth
(tools/handeye plot, Figures 9-11).

Which points: STATUS names the points of the running skill in role order (point_names); the
tool point is the one the skill positions (SKILL_ROLES: S of position and hold, X of
align-point, L_d of align, pose and gamma), the targets are P (and S, T where the skill puts
a tool line through them). A STATUS of a request that names no points yet keeps the names of
the request's last STATUS that did.

From the images: each FEATURES frame's tool and target points, triangulated (eq. 14-16) with
the calibration the daemon used at that time: the nominal cameras of the cameras file, then
those of every CMD_SET_CAMERAS in the log from when handeyed acknowledged it as applied. The
daemon itself filters its estimates (eq. 17); these are the closed-form points of each frame.

From the truth (SIM_TRUTH, for scoring only): a point SIM_TRUTH names is taken as it is; a
setpoint feature of the tracker's configuration (c1, c2, d1, d2, Figure 6) is built in the
true cameras' images from the true c1 and c2, with the d1, d2 the tracker had applied to the
frame of that SIM_TRUTH (the frame's cmd_sender, cmd_seq and the log's TRACKER_COMMANDs),
and triangulated with the true cameras.

Samples are grouped into segments: one request, step, tool point and setpoint (d1, d2) each,
so that a station change breaks the path instead of drawing a jump as motion."""
import bisect
import math

import numpy as np

from hetools import cameras, geom, ini

# skill_request_t.SKILL_* -> (index of the tool point, indices of the targets, number of
# points) in STATUS.point_names (libvs's point slots P, S, T, tool, L_d, M_d that it uses)
SKILL_ROLES = {
    "POSITION": (1, (0,), 2),          # P, S
    "POSE": (3, (0, 1, 2), 5),         # P, S, T, L_d, M_d
    "ALIGN": (2, (0, 1), 3),           # P, S, L_d
    "ALIGN_POINT": (2, (0,), 4),       # P, S, X, L_d
    "GAMMA": (3, (0, 1, 2), 5),        # P, S, T, L_d, M_d
    "HOLD": (1, (), 2),                # (P), S
}


class K:
    """The message constants used here, from the generated types (K.load() first)."""

    @classmethod
    def load(cls):
        if hasattr(cls, "roles"):
            return
        from hetools import lcmutil
        h = lcmutil.types()
        cls.roles = {getattr(h.skill_request_t, "SKILL_" + k): v for k, v in SKILL_ROLES.items()}
        cls.servoing = (h.status_t.STATE_RUNNING, h.status_t.STATE_CONVERGED)
        cls.applied = (h.ack_t.RESULT_APPLIED, h.ack_t.RESULT_DUPLICATE)
        cls.set_cameras = h.skill_request_t.CMD_SET_CAMERAS
        cls.set_setpoint = h.tracker_command_t.CMD_SET_SETPOINT
        cls.point, cls.ok, cls.lost = (h.feature_t.KIND_POINT, h.feature_t.STATUS_OK,
                                       h.feature_t.STATUS_LOST)


# SIM_TRUTH's image_seq names the frame rendered from that state unless the frame's capture
# time is further off than this (a restarted process counts its seq from 0 again)
FRAME_MATCH_US = 500_000


class Path:
    """Samples of one point series: log time t (s), message time u (us), frame seq, segment
    key and the position p (W, mm)."""

    def __init__(self):
        self.t, self.u, self.seq, self.key, self.p = [], [], [], [], []

    def add(self, t, u, seq, key, p):
        self.t.append(t)
        self.u.append(u)
        self.seq.append(seq)
        self.key.append(key)
        self.p.append(tuple(float(x) for x in p))

    def __len__(self):
        return len(self.t)

    def segments(self):
        """[(start, end)] index ranges (end exclusive) of constant key."""
        out, s = [], 0
        for i in range(1, len(self.key) + 1):
            if i == len(self.key) or self.key[i] != self.key[s]:
                out.append((s, i))
                s = i
        return out

    def col(self, k, s=0, e=None):
        return [p[k] for p in self.p[s:e]]

    def speed(self, half=2):
        """(t, |dp/dt| mm/s): central differences over up to half samples each side, within a
        segment (never across a station change)."""
        ts, vs = [], []
        for s, e in self.segments():
            for i in range(s, e):
                a, b = max(s, i - half), min(e - 1, i + half)
                dt = (self.u[b] - self.u[a]) / 1e6
                if b > a and dt > 0:
                    ts.append(self.t[i])
                    vs.append(math.dist(self.p[b], self.p[a]) / dt)
        return ts, vs

    def stations(self):
        """[(setpoint (d1, d2) or None, median position)] per setpoint, in order of first use
        (a target is W-fixed while its setpoint holds)."""
        groups = {}
        for k, p in zip(self.key, self.p):
            groups.setdefault(k[-1], []).append(p)
        return [(d, [float(np.median([p[k] for p in ps])) for k in range(3)])
                for d, ps in groups.items()]

    def range(self):
        return [[min(self.col(k)), max(self.col(k))] for k in range(3)] if self.p else None


def rig_of(nominal):
    """[(R, c, fx, fy, cx, cy, dist)] of cameras.nominal's output."""
    return [(np.asarray(R, float), np.asarray(c, float), i["fx_px"], i["fy_px"], i["cx_px"],
             i["cy_px"], (i["k1"], i["k2"], i["p1"], i["p2"])) for c, R, i in nominal]


def setpoint_defs(path):
    """{name: (c1, c2, d1, d2)} of the setpoint features of a tracker config."""
    out = {}
    for name, sec in ini.load(path).items():
        it = sec.items
        if name.startswith("feature ") and it.get("type") == "setpoint":
            out[name[8:].strip()] = (it.get("c1"), it.get("c2"), float(it.get("d1", 0)),
                                     float(it.get("d2", 0)))
    return out


def image_point(f, rig):
    """The triangulated position of the point feature f in the calibration rig, or None."""
    if f.kind != K.point or K.lost in f.status:
        return None
    try:
        xs = [geom.pixel_to_point(fx, fy, cx, cy, d, f.u_px[i], f.v_px[i])
              for i, (_, _, fx, fy, cx, cy, d) in enumerate(rig)]
        return geom.triangulate([(R, c) for R, c, *_ in rig], xs)
    except ValueError:
        return None


def true_rig(m):
    """[(R, c, fx, fy, cx, cy)] of SIM_TRUTH's true cameras."""
    return [(geom.quat_matrix(m.cam_q[i]), np.asarray(m.cam_c_mm[i], float), m.cam_fx_px[i],
             m.cam_fy_px[i], m.cam_cx_px[i], m.cam_cy_px[i]) for i in (0, 1)]


def true_setpoint(c1, c2, d, rig):
    """A setpoint s = c1 + d2 (c2 - c1) + d1 p (Figure 6; p = (c2 - c1) turned +90 deg in the
    image) built in each true camera's image of the true corners c1, c2 and triangulated."""
    d1, d2 = d
    xs = []
    for R, c, fx, fy, cx, cy in rig:
        a, b = geom.project(R, c, fx, fy, cx, cy, c1), geom.project(R, c, fx, fy, cx, cy, c2)
        if a is None or b is None:
            return None
        ex, ey = b[0] - a[0], b[1] - a[1]
        u, v = a[0] + d2 * ex - d1 * ey, a[1] + d2 * ey + d1 * ex
        xs.append(((u - cx) / fx, (v - cy) / fy))
    try:
        return geom.triangulate([(R, c) for R, c, *_ in rig], xs)
    except ValueError:
        return None


def setpoint_agrees(f, c1, c2, d, tol_px=0.5):
    """Whether the setpoint feature f is where its definition (c1, c2 features, d = (d1, d2))
    puts it in every camera where all three are tracked (STATUS_OK), within tol_px."""
    d1, d2 = d
    for i in (0, 1):
        if K.ok != f.status[i] or K.ok != c1.status[i] or K.ok != c2.status[i]:
            continue
        ex, ey = c2.u_px[i] - c1.u_px[i], c2.v_px[i] - c1.v_px[i]
        u, v = c1.u_px[i] + d2 * ex - d1 * ey, c1.v_px[i] + d2 * ey + d1 * ex
        if math.hypot(u - f.u_px[i], v - f.v_px[i]) > tol_px:
            return False
    return True


class Roles:
    """What the daemon servoed on each frame: STATUS by the capture time of the features it
    used (image_utime), with the names of the request's last STATUS that named points."""

    def __init__(self, statuses):
        rows, last = [], {}
        for _, m in sorted(statuses, key=lambda x: x[1].image_utime):
            if m.image_utime <= 0:
                continue
            names = tuple(m.point_names)
            if names:
                last[(m.request_id, m.skill)] = names
            names = last.get((m.request_id, m.skill), ())
            tool, tgt = None, ()
            roles = K.roles.get(m.skill)
            if m.state in K.servoing and roles and len(names) == roles[2]:
                i, targets, _ = roles
                tool, tgt = names[i], tuple(names[k] for k in targets if names[k])
            rows.append((m.image_utime, (m.request_id, m.step), tool, tgt))
        self.u = [r[0] for r in rows]
        self.rows = rows

    def at(self, utime):
        """(segment base key, tool name, target names) servoed on the frame captured at utime,
        or None."""
        k = bisect.bisect_right(self.u, utime) - 1
        return self.rows[k][1:] if k >= 0 and self.rows[k][2] else None


class Timeline:
    """Values that change at log times: at(t) is the last one set at or before t."""

    def __init__(self, first):
        self.t, self.v = [float("-inf")], [first]

    def set(self, t, v):
        self.t.append(t)
        self.v.append(v)

    def at(self, t):
        return self.v[bisect.bisect_right(self.t, t) - 1]


class CornerPaths:
    """The corner and target series of a log (read_log's raw messages, in log order)."""

    def __init__(self, raw, cameras_path, tracker_path):
        K.load()
        self.notes = []
        self.image, self.truth = Path(), Path()
        self.targets_image, self.targets_truth = {}, {}
        self.commanded = ([], [], [])          # t, |corner velocity| mm/s, |w| deg/s
        self.cameras_used = [{"t_s": 0.0, "from": cameras_path}]
        self.tools, self.target_names = set(), set()
        self.missing, self.mismatch = set(), set()
        self.rig = Timeline(rig_of(cameras.nominal(cameras_path)))
        try:
            self.sp_defs = setpoint_defs(tracker_path)
        except ini.IniError as e:
            self.sp_defs = {}
            self.notes.append(f"no setpoint definitions ({e}): setpoints have no truth")
        self.roles = Roles(raw["STATUS"])
        self.tc = {(m.sender, m.seq): m for _, m in raw["TRACKER_COMMAND"]
                   if m.command == K.set_setpoint}
        self.sp_acked = Timeline({})
        self.frames = {}                        # seq -> (utime, roles, setpoint d1, d2)
        self.by_utime = {}                      # capture utime -> tool point (images)
        self._acks(raw["SKILL"], raw["ACK"])
        for t, m in raw["FEATURES"]:
            self._frame(t, m)
        for t, m in raw["SIM_TRUTH"]:
            self._truth(t, m)
        for t, m in raw["TWIST"]:
            self._twist(t, m)
        self._summarise_notes(raw)

    def _acks(self, skills, acks):
        """The calibration and setpoint timelines from what handeyed and the tracker applied."""
        cams = {(m.sender, m.seq): m for _, m in skills if m.command == K.set_cameras}
        sp = {}
        for t, a in acks:
            if a.result not in K.applied:
                continue
            if a.process == "handeyed" and (a.sender, a.seq) in cams:
                self._set_cameras(t, cams.pop((a.sender, a.seq)))
            elif a.process == "handeye-tracker" and (a.sender, a.seq) in self.tc:
                c = self.tc[(a.sender, a.seq)]
                sp = dict(sp, **{c.name: (c.d1, c.d2)})
                self.sp_acked.set(t, sp)
        for m in cams.values():
            self.notes.append(f"CMD_SET_CAMERAS from {m.sender} seq {m.seq} has no ACK from "
                              "handeyed in the log: its calibration is not used")

    def _set_cameras(self, t, m):
        what = f"CMD_SET_CAMERAS from {m.sender} seq {m.seq}"
        try:
            self.rig.set(t, rig_of(cameras.nominal(what, m.task_text)))
            self.cameras_used.append({"t_s": round(t, 6), "from": what})
        except (ini.IniError, KeyError, ValueError) as e:
            self.notes.append(f"{what} not understood ({e}): its calibration is not used")

    def _setpoints(self, m):
        """{setpoint name: (d1, d2) or None} the tracker had applied to frame m (None: not in
        the log, or the frame's images do not agree with the definition)."""
        out = {}
        feats = {f.name: f for f in m.features}
        for f in m.features:
            if f.name not in self.sp_defs:
                continue
            if not f.cmd_sender:
                d = self.sp_defs[f.name][2:]
            else:
                c = self.tc.get((f.cmd_sender, f.cmd_seq))
                d = (c.d1, c.d2) if c else None
            c1, c2 = (feats.get(n) for n in self.sp_defs[f.name][:2])
            if d is not None and c1 is not None and c2 is not None and \
                    not setpoint_agrees(f, c1, c2, d):
                self.mismatch.add(f.name)
                d = None
            out[f.name] = d
        return out

    def _frame(self, t, m):
        r = self.roles.at(m.utime)
        sp = self._setpoints(m)
        self.frames[m.seq] = (m.utime, r, sp)
        if r is None:
            return
        base, tool, targets = r
        feats = {f.name: f for f in m.features}
        rig = self.rig.at(t)
        for name in (tool,) + targets:
            f = feats.get(name)
            p = image_point(f, rig) if f is not None else None
            if p is None:
                continue
            key = base + (name, sp.get(name))
            if name == tool:
                self.image.add(t, m.utime, m.seq, key, p)
                self.by_utime[m.utime] = p
                self.tools.add(name)
            else:
                self.targets_image.setdefault(name, Path()).add(t, m.utime, m.seq, key, p)
                self.target_names.add(name)

    def _truth(self, t, m):
        fr = self.frames.get(m.image_seq)
        if fr is not None and abs(fr[0] - m.utime) <= FRAME_MATCH_US:
            r, sp = fr[1], fr[2]
        else:
            r, sp = self.roles.at(m.utime), dict(
                {n: d[2:] for n, d in self.sp_defs.items()}, **self.sp_acked.at(t))
        if r is None:
            return
        base, tool, targets = r
        pts = dict(zip(m.point_names, m.points_mm))
        rig = None
        for name in (tool,) + targets:
            if name in pts:
                p = pts[name]
            else:
                rig = rig or true_rig(m)
                p = self._true_setpoint(name, pts, sp.get(name), rig)
            if p is None:
                continue
            key = base + (name, sp.get(name))
            if name == tool:
                self.truth.add(t, m.utime, m.image_seq, key, p)
            else:
                self.targets_truth.setdefault(name, Path()).add(t, m.utime, m.image_seq, key, p)

    def _true_setpoint(self, name, pts, d, rig):
        df = self.sp_defs.get(name)
        if df is None or df[0] not in pts or df[1] not in pts or d is None:
            self.missing.add(name)
            return None
        return true_setpoint(np.asarray(pts[df[0]], float), np.asarray(pts[df[1]], float), d,
                             rig)

    def _twist(self, t, m):
        """The commanded velocity of the corner: u + w x (S - a), S from the frame it used."""
        s = self.by_utime.get(m.image_utime)
        if s is None:
            return
        v = np.asarray(m.v_mmps) + np.cross(m.w_radps, s - np.asarray(m.a_mm))
        self.commanded[0].append(t)
        self.commanded[1].append(float(np.linalg.norm(v)))
        self.commanded[2].append(math.degrees(float(np.linalg.norm(m.w_radps))))

    def _summarise_notes(self, raw):
        if not self.roles.rows or not any(r[2] for r in self.roles.rows):
            self.notes.append("no STATUS names a servoed point: no corner path")
        elif raw["FEATURES"] and not self.image:
            self.notes.append("no servoed point was seen in both cameras: no corner path "
                              "from the images")
        if self.missing:
            self.notes.append("no truth for " + ", ".join(sorted(self.missing)) + " (not in "
                              "SIM_TRUTH, not a setpoint of the tracker config, or its d1, d2 "
                              "not in the log)")
        if self.mismatch:
            self.notes.append(", ".join(sorted(self.mismatch)) + ": the images do not agree "
                              "with the setpoint definition of the tracker config (the frames "
                              "where they differ have no truth)")
        if raw["SIM_TRUTH"] == [] and self.image:
            self.notes.append("no SIM_TRUTH: the corner is drawn from the images only")

    def image_minus_truth(self):
        """{"pairs", "median_mm", "max_mm"}: the image corner against the true one, frame by
        frame (same seq, same segment), or None."""
        truth = {(s, k): p for s, k, p in zip(self.truth.seq, self.truth.key, self.truth.p)}
        d = sorted(math.dist(p, truth[(s, k)]) for s, k, p in
                   zip(self.image.seq, self.image.key, self.image.p) if (s, k) in truth)
        if not d:
            return None
        return {"pairs": len(d), "median_mm": d[len(d) // 2], "max_mm": d[-1]}

    @staticmethod
    def station_errors(tool, targets):
        """[{"step", "t_s", "samples", "mm"}] per segment of the tool path: at its last sample,
        the distance from the tool point to the nearest target point of the same frame and
        step (None if no target was seen on that frame)."""
        at = {}
        for p in targets.values():
            for seq, k, x in zip(p.seq, p.key, p.p):
                at.setdefault((seq, k[:2]), []).append(x)
        out = []
        for s, e in tool.segments():
            i = e - 1
            d = [math.dist(tool.p[i], x) for x in at.get((tool.seq[i], tool.key[i][:2]), ())]
            out.append({"step": tool.key[i][1], "t_s": tool.t[i], "samples": e - s,
                        "mm": min(d, default=None)})
        return out

    def summary(self):
        def path(p):
            if not p:
                return None
            _, vs = p.speed()
            return {"samples": len(p), "segments": len(p.segments()), "range_mm": p.range(),
                    "speed_max_mmps": max(vs, default=None)}

        def targets(paths):
            return {n: [{"setpoint": d, "mm": m} for d, m in p.stations()]
                    for n, p in paths.items()}
        return {"tool_points": sorted(self.tools), "target_points": sorted(self.target_names),
                "image": path(self.image), "truth": path(self.truth),
                "commanded_speed_max_mmps": max(self.commanded[1], default=None),
                "image_minus_truth": self.image_minus_truth(),
                "stations_image": self.station_errors(self.image, self.targets_image),
                "stations_truth": self.station_errors(self.truth, self.targets_truth),
                "targets_image": targets(self.targets_image),
                "targets_truth": targets(self.targets_truth),
                "cameras": self.cameras_used}
