"""tools/handeye plot LOG: PNG plots of an LCM log, as the report's Figures 8-11.

  path.png     x/y and y/z projections (Figures 8, 9) of the servoed tool corner (the point
               the running skill positions, STATUS's S role) and of its targets (the P role):
               from the images (FEATURES triangulated with the daemon's calibration) and from
               the truth (SIM_TRUTH), with the target's true corners
  motion.png   velocity magnitudes (upper) and Cartesian positions (lower) of that corner over
               time (Figures 10, 11): commanded (TWIST at the corner), from the images, true
  error.png    error norm over time from STATUS, in unit-focal terms and in pixels, with the
               task steps
  truth.png    true tool position over time and the distance between the closest true tool and
               target corners (SIM_TRUTH): how well the corners touch
  plots.json   what was read and drawn: message counts per channel, time span, value ranges,
               the corner's series (samples, ranges, speeds, image against truth, the
               calibrations used), the labels of every figure, notes

The daemon's calibration is --cameras's nominal cameras until a CMD_SET_CAMERAS in the log is
applied (then its cameras); setpoint features (Figure 6) take their definitions from
--tracker-config for the truth. A log without FEATURES, STATUS roles or SIM_TRUTH draws what
it has (without a corner: the tool frame's origin) and says what is missing in the figure and
on stdout. The log is read with the lcm Python EventLog; types from build/lcmtypes/python.
"""
import argparse
import json
import math
import os
import sys

from hetools import channels, corner, ini, lcmutil, paths

CHANNELS = ("ARM_STATE", "TWIST", "STATUS", "SIM_TRUTH", "FEATURES")
RAW = ("FEATURES", "STATUS", "SIM_TRUTH", "TWIST", "TRACKER_COMMAND", "SKILL", "ACK")
DEFAULT_TRACKER = os.path.join(paths.ROOT, "config", "tracker.ini")


class Series:
    def __init__(self):
        self.t = []
        self.rows = []

    def add(self, t, row):
        self.t.append(t)
        self.rows.append(row)

    def col(self, i):
        return [r[i] for r in self.rows]

    def __len__(self):
        return len(self.t)


def _rows():
    """{key: row of a decoded message for its Series} of the channels with a Series."""
    return {
        "ARM_STATE": lambda m: (*m.tool_p_mm, *m.tool_v_mmps, *m.tool_w_radps, m.state),
        "TWIST": lambda m: (*m.v_mmps, *m.w_radps, m.mode),
        "STATUS": lambda m: (m.error_norm, m.error_px, m.state, m.step, m.nsteps, m.step_name,
                             m.request_id),
        "SIM_TRUTH": lambda m: (*m.tool_p_mm, closest_corners(
            dict(zip(m.point_names, (tuple(p) for p in m.points_mm))))),
    }


def open_log(path):
    import lcm
    try:
        with open(path, "rb") as f:
            magic = f.read(4)
    except OSError as e:
        sys.exit(f"handeye plot: cannot read {path}: {e.strerror}")
    if magic != bytes.fromhex("EDA1DA01"):
        sys.exit(f"handeye plot: {path} is not an LCM log (no event sync word at its start)")
    try:
        return lcm.EventLog(path, "r")
    except (OSError, ValueError) as e:
        sys.exit(f"handeye plot: cannot open {path} as an LCM log: {e}")


def read_log(path, prefix=""):
    """Reads the channels the plots need. Returns (data dict, counts, notes); data["raw"] holds
    the decoded messages of RAW as [(log time s, message)]."""
    h = lcmutil.types()
    keys = set(CHANNELS) | set(RAW)
    dec = {channels.name(getattr(channels, k), prefix):
           (k, getattr(h, channels.TYPE[getattr(channels, k)])) for k in keys}
    rows = _rows()
    data = {k: Series() for k in CHANNELS}
    data["raw"] = {k: [] for k in RAW}
    data["TARGET_POINTS"] = {}
    counts, bad = {}, {}
    t0 = None
    log = open_log(path)
    for ev in log:
        t0 = ev.timestamp if t0 is None else t0
        counts[ev.channel] = counts.get(ev.channel, 0) + 1
        if ev.channel not in dec:
            continue
        key, typ = dec[ev.channel]
        try:
            m = typ.decode(ev.data)
        except Exception:
            bad[key] = bad.get(key, 0) + 1
            continue
        t = (ev.timestamp - t0) / 1e6
        if key in rows:
            data[key].add(t, rows[key](m))
        if key in RAW:
            data["raw"][key].append((t, m))
        if key == "SIM_TRUTH":
            data["TARGET_POINTS"] = {n: tuple(p) for n, p in zip(m.point_names, m.points_mm)
                                     if n.startswith("target.")}
    log.close()
    notes = [f"no {prefix}HANDEYE_{k} messages in this log" for k in CHANNELS
             if not data[k] and not data["raw"].get(k)]
    notes += [f"{n} {prefix}HANDEYE_{k} messages did not decode (skipped)"
              for k, n in sorted(bad.items())]
    return data, counts, notes


def closest_corners(pts):
    """Smallest distance between a true tool corner and a true target corner, mm (None if the
    scene names none)."""
    corners = (".bl", ".br", ".tl", ".tr")
    tool = [p for n, p in pts.items() if n.startswith("tool.") and n.endswith(corners)]
    target = [p for n, p in pts.items() if n.startswith("target.") and n.endswith(corners)]
    if not tool or not target:
        return None
    return min(math.dist(a, b) for a in tool for b in target)


def _note(ax, text):
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", fontsize=9,
            color="0.35", wrap=True, gid="note")


def _save(plt, fig, title, path, grid=(), drawn=None):
    """Grids the axes in grid, titles the figure and writes it to path (PNG, 100 dpi); the
    labels of its curves (legends) and notes go to drawn[file name]."""
    for ax in grid:
        ax.grid(True, alpha=0.3)
    if drawn is not None:
        drawn[os.path.basename(path)] = [
            x for ax in fig.axes for x in ax.get_legend_handles_labels()[1]
            + [f"note: {t.get_text()}" for t in ax.texts if t.get_gid() == "note"]]
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _segments(ax, path, fx, fy, fmt, label, **kw):
    """Draws a corner.Path as one curve broken between its segments (a station change is a
    break, not motion); fx, fy: index range -> x, y values."""
    if not path:
        return
    xs, ys = [], []
    for s, e in path.segments():
        xs += list(fx(s, e)) + [math.nan]
        ys += list(fy(s, e)) + [math.nan]
    ax.plot(xs, ys, fmt, label=label, **kw)


def _tool_names(cp):
    return ", ".join(sorted(cp.tools)) or "tool point"


def _path_corner(ax, cp, i, j):
    """The servoed corner and its targets in one projection. Returns whether a corner path
    was drawn."""
    tool = _tool_names(cp)
    if cp.image:
        _segments(ax, cp.image, lambda s, e: cp.image.col(i, s, e),
                  lambda s, e: cp.image.col(j, s, e), "-", f"{tool}, images", lw=1, color="C0")
        ax.plot(cp.image.col(i)[-1:], cp.image.col(j)[-1:], "o", ms=4, color="C0")
    if cp.truth:
        _segments(ax, cp.truth, lambda s, e: cp.truth.col(i, s, e),
                  lambda s, e: cp.truth.col(j, s, e), "--", f"{tool}, SIM_TRUTH", lw=1,
                  color="C1")
    for paths, mk, color, src in ((cp.targets_image, "x", "C2", "images"),
                                  (cp.targets_truth, "+", "C3", "SIM_TRUTH")):
        med = [m for p in paths.values() for _, m in p.stations()]
        if med:
            ax.plot([p[i] for p in med], [p[j] for p in med], mk, ms=7, color=color,
                    label=f"targets {', '.join(sorted(paths))}, {src}")
    return bool(cp.image or cp.truth)


def _path_origin(ax, data, i, j):
    """Without a servoed corner: the tool frame's origin (ARM_STATE, SIM_TRUTH)."""
    arm, truth = data["ARM_STATE"], data["SIM_TRUTH"]
    if arm:
        ax.plot(arm.col(i), arm.col(j), "-", lw=1, label="tool frame origin, ARM_STATE")
    if truth:
        ax.plot(truth.col(i), truth.col(j), "--", lw=1, label="tool frame origin, SIM_TRUTH")
    return bool(arm or truth)


def plot_path(plt, data, cp, out, title, drawn=None):
    fig, axes = plt.subplots(1, 2, figsize=(11, 5))
    tgt = data["TARGET_POINTS"]
    for ax, (i, j, xl, yl) in zip(axes, ((0, 1, "x (mm)", "y (mm)"), (1, 2, "y (mm)", "z (mm)"))):
        drawn_any = _path_corner(ax, cp, i, j)
        if not drawn_any:
            _note(ax, "no servoed corner in this log" + (": the tool frame's origin"
                                                         if _path_origin(ax, data, i, j) else ""))
        if tgt:
            ax.plot([p[i] for p in tgt.values()], [p[j] for p in tgt.values()], "s", ms=3,
                    color="0.5", label="target corners, SIM_TRUTH")
        if ax.get_legend_handles_labels()[1]:
            ax.legend(fontsize=8)
            ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.grid(True, alpha=0.3)
    axes[0].set_title("x/y projection")
    axes[1].set_title("y/z projection")
    _save(plt, fig, title, os.path.join(out, "path.png"), drawn=drawn)


def _speeds_corner(a1, cp):
    tool = _tool_names(cp)
    t, v, w = cp.commanded
    if t:
        a1.plot(t, v, "-", lw=1, color="C0", label=f"|u + w x ({tool} - a)| commanded (TWIST)")
    for path, fmt, color, src in ((cp.image, "-", "C2", "images"),
                                  (cp.truth, "--", "C1", "SIM_TRUTH")):
        ts, vs = path.speed()
        if ts:
            a1.plot(ts, vs, fmt, lw=0.8, color=color, label=f"|d {tool}/dt|, {src}")
    if t:
        a1b = a1.twinx()
        a1b.plot(t, w, ":", lw=1, color="C3", label="|w| commanded, deg/s")
        a1b.set_ylabel("deg/s")
        a1b.legend(fontsize=8, loc="upper right")


def _speeds_origin(a1, data):
    """Without a servoed corner: the tool frame's velocities (TWIST, ARM_STATE)."""
    arm, tw = data["ARM_STATE"], data["TWIST"]
    if tw:
        a1.plot(tw.t, [math.hypot(*r[0:3]) for r in tw.rows], "-", lw=1,
                label="|u| commanded (TWIST), mm/s")
    if arm:
        a1.plot(arm.t, [math.hypot(*r[3:6]) for r in arm.rows], "-", lw=1,
                label="|v| tool frame (ARM_STATE), mm/s")


def _positions(a2, data, cp):
    if cp.image or cp.truth:
        for k, name in enumerate("xyz"):
            for path, fmt, src in ((cp.image, "-", "images"), (cp.truth, "--", "SIM_TRUTH")):
                _segments(a2, path, lambda s, e: path.t[s:e], lambda s, e: path.col(k, s, e),
                          fmt, f"{name} {src}", lw=1, color=f"C{k}")
        return f"Cartesian positions of {_tool_names(cp)}"
    arm, truth = data["ARM_STATE"], data["SIM_TRUTH"]
    for k, name in enumerate("xyz"):
        if arm:
            a2.plot(arm.t, arm.col(k), "-", lw=1, color=f"C{k}", label=f"{name} ARM_STATE")
        if truth:
            a2.plot(truth.t, truth.col(k), "--", lw=1, color=f"C{k}", label=f"{name} SIM_TRUTH")
    if not (arm or truth):
        _note(a2, "no servoed corner, ARM_STATE or SIM_TRUTH in this log: no positions")
    return "Cartesian positions of the tool frame's origin (no servoed corner)"


def plot_motion(plt, data, cp, out, title, drawn=None):
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    if cp.image or cp.truth:
        _speeds_corner(a1, cp)
        a1.set_title(f"velocity magnitudes of {_tool_names(cp)}")
    else:
        _speeds_origin(a1, data)
        a1.set_title("velocity magnitudes of the tool frame (no servoed corner)")
    if a1.get_legend_handles_labels()[1]:
        a1.legend(fontsize=8, loc="upper left")
    else:
        _note(a1, "no servoed corner, TWIST or ARM_STATE in this log: no velocities")
    a1.set(ylabel="mm/s")
    a2.set_title(_positions(a2, data, cp))
    if a2.get_legend_handles_labels()[1]:
        a2.legend(fontsize=8, ncol=3)
    a2.set(ylabel="mm (world)", xlabel="time (s)")
    _save(plt, fig, title, os.path.join(out, "motion.png"), grid=(a1, a2), drawn=drawn)


def plot_error(plt, data, out, title, drawn=None):
    fig, ax = plt.subplots(figsize=(10, 4.5))
    st = data["STATUS"]
    if st:
        ax.semilogy(st.t, [max(r[0], 1e-9) for r in st.rows], "-", lw=1,
                    label="|e| (unit focal)")
        ax2 = ax.twinx()
        ax2.plot(st.t, [r[1] for r in st.rows], "-", lw=0.8, color="C1", alpha=0.7,
                 label="largest error, px")
        ax2.set_ylabel("px")
        prev = None
        for t, r in zip(st.t, st.rows):
            if r[3] != prev and r[4] > 0:
                ax.axvline(t, color="0.7", lw=0.6)
                ax.text(t, 1.0, f" {r[3] + 1}{' ' + r[5] if r[5] else ''}", rotation=90,
                        va="top", fontsize=7, transform=ax.get_xaxis_transform())
                prev = r[3]
        ax.legend(fontsize=8, loc="upper left")
        ax2.legend(fontsize=8, loc="upper right")
    else:
        _note(ax, "no STATUS in this log: no error norm")
    ax.set(xlabel="time (s)", ylabel="|e|", title="error norm (STATUS)")
    _save(plt, fig, title, os.path.join(out, "error.png"), grid=(ax,), drawn=drawn)


def plot_truth(plt, data, out, title, drawn=None):
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    tr = data["SIM_TRUTH"]
    if tr:
        for k, name in enumerate("xyz"):
            a1.plot(tr.t, tr.col(k), "-", lw=1, label=f"true tool {name}")
        a1.legend(fontsize=8)
        d = [(t, r[3]) for t, r in zip(tr.t, tr.rows) if r[3] is not None]
        if d:
            a2.plot([x[0] for x in d], [x[1] for x in d], "-", lw=1)
            a2.axhline(1.0, color="C3", lw=0.8, ls="--", label="1 mm (report §5.2)")
            a2.legend(fontsize=8)
        else:
            _note(a2, "SIM_TRUTH names no tool.* and target.* corners")
    else:
        _note(a1, "no SIM_TRUTH in this log: no true positions")
        _note(a2, "no SIM_TRUTH in this log")
    a1.set(ylabel="mm (world)", title="true tool position (SIM_TRUTH)")
    a2.set(ylabel="mm", xlabel="time (s)", title="closest true tool corner to a true target corner")
    _save(plt, fig, title, os.path.join(out, "truth.png"), grid=(a1, a2), drawn=drawn)


def summary(data, counts, notes, path, cp, drawn):
    def rng(series, idx):
        if not series:
            return None
        return [[min(series.col(i)), max(series.col(i))] for i in idx]
    st = data["STATUS"]
    return {
        "log": os.path.abspath(path), "counts": counts, "notes": notes,
        "time_span_s": max([s.t[-1] for s in (data[k] for k in CHANNELS) if s]
                           + [ms[-1][0] for ms in data["raw"].values() if ms] or [0.0]),
        "arm_tool_range_mm": rng(data["ARM_STATE"], (0, 1, 2)),
        "truth_tool_range_mm": rng(data["SIM_TRUTH"], (0, 1, 2)),
        "twist_speed_max_mmps": max((math.hypot(*r[0:3]) for r in data["TWIST"].rows),
                                    default=None),
        "error_norm_last": st.rows[-1][0] if st else None,
        "closest_corners_min_mm": min((r[3] for r in data["SIM_TRUTH"].rows
                                       if r[3] is not None), default=None),
        "corner": cp.summary(),
        "drawn": drawn,
        "figures": ["path.png", "motion.png", "error.png", "truth.png"],
    }


def plot(path, out=None, prefix="", title=None, cameras_path=None, tracker_path=None):
    """Draws the four figures of log path into out (default <log>.plots/). cameras_path: the
    daemon's calibration before any CMD_SET_CAMERAS in the log (default config/cameras.ini);
    tracker_path: the tracker config defining the setpoints (default config/tracker.ini).
    Returns the summary dict (also written as plots.json)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out = out or (os.path.splitext(path)[0] + ".plots")
    os.makedirs(out, exist_ok=True)
    data, counts, notes = read_log(path, prefix)
    try:
        cp = corner.CornerPaths(data["raw"], cameras_path or paths.DEFAULT_CAMERAS,
                                tracker_path or DEFAULT_TRACKER)
    except (ini.IniError, KeyError, ValueError) as e:
        sys.exit(f"handeye plot: the calibration {cameras_path or paths.DEFAULT_CAMERAS}: {e}")
    notes += cp.notes
    title = title or os.path.basename(path)
    drawn = {}
    plot_path(plt, data, cp, out, title, drawn)
    plot_motion(plt, data, cp, out, title, drawn)
    plot_error(plt, data, out, title, drawn)
    plot_truth(plt, data, out, title, drawn)
    s = summary(data, counts, notes, path, cp, drawn)
    s["out"] = os.path.abspath(out)
    with open(os.path.join(out, "plots.json"), "w") as f:
        json.dump(s, f, indent=1)
    return s


def main(argv):
    ap = argparse.ArgumentParser(prog="tools/handeye plot", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("log", help="LCM log file (tools/handeye record)")
    ap.add_argument("-o", "--out", help="output directory (default: LOG without its extension "
                                        "+ .plots/)")
    ap.add_argument("--prefix", default="", help="channel prefix of the logged system")
    ap.add_argument("--title", help="figure title (default: the log's name)")
    ap.add_argument("--cameras", default=paths.DEFAULT_CAMERAS,
                    help="the daemon's calibration until the log's first applied "
                         "CMD_SET_CAMERAS (default config/cameras.ini)")
    ap.add_argument("--tracker-config", default=DEFAULT_TRACKER,
                    help="the tracker config whose setpoint features (c1, c2, d1, d2) give "
                         "the truth of a setpoint (default config/tracker.ini)")
    a = ap.parse_args(argv)
    if not os.path.isfile(a.log):
        sys.exit(f"handeye plot: {a.log}: no such file")
    s = plot(a.log, a.out, a.prefix, a.title, a.cameras, a.tracker_config)
    for n in s["notes"]:
        print(f"note: {n}")
    total = sum(s["counts"].values())
    print(f"handeye plot: {total} messages over {s['time_span_s']:.1f} s -> "
          + ", ".join(os.path.join(s["out"], f) for f in s["figures"]))
    return 0
