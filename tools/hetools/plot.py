"""tools/handeye plot LOG: PNG plots of an LCM log, as the report's Figures 8-11.

  path.png     x/y and y/z projections of the tool path (Figures 8, 9): the arm's own report
               (ARM_STATE) and the truth (SIM_TRUTH), with the target's true corners
  motion.png   velocity magnitudes (upper) and Cartesian positions of the tool (lower) over
               time (Figures 10, 11): commanded (TWIST), measured (ARM_STATE), true (SIM_TRUTH)
  error.png    error norm over time from STATUS, in unit-focal terms and in pixels, with the
               task steps
  truth.png    true tool position over time and the distance between the closest true tool and
               target corners (SIM_TRUTH): how well the corners touch
  plots.json   what was read: message counts per channel, time span, value ranges, notes

Channels that are missing leave a note in the figure and on stdout; the other figures are
still drawn. The log is read with the lcm Python EventLog; types from build/lcmtypes/python.
"""
import argparse
import json
import math
import os
import sys

from hetools import channels, lcmutil

CHANNELS = ("ARM_STATE", "TWIST", "STATUS", "SIM_TRUTH")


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


def read_log(path, prefix=""):
    """Reads the channels the plots need. Returns (data dict, counts, notes)."""
    import lcm
    h = lcmutil.types()
    dec = {channels.name(channels.ARM_STATE, prefix): ("ARM_STATE", h.arm_state_t),
           channels.name(channels.TWIST, prefix): ("TWIST", h.twist_t),
           channels.name(channels.STATUS, prefix): ("STATUS", h.status_t),
           channels.name(channels.SIM_TRUTH, prefix): ("SIM_TRUTH", h.sim_truth_t)}
    data = {k: Series() for k in CHANNELS}
    data["TARGET_POINTS"] = {}
    counts, bad = {}, {}
    t0 = None
    try:
        with open(path, "rb") as f:
            magic = f.read(4)
    except OSError as e:
        sys.exit(f"handeye plot: cannot read {path}: {e.strerror}")
    if magic != bytes.fromhex("EDA1DA01"):
        sys.exit(f"handeye plot: {path} is not an LCM log (no event sync word at its start)")
    try:
        log = lcm.EventLog(path, "r")
    except (OSError, ValueError) as e:
        sys.exit(f"handeye plot: cannot open {path} as an LCM log: {e}")
    for ev in log:
        if t0 is None:
            t0 = ev.timestamp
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
        if key == "ARM_STATE":
            data[key].add(t, (*m.tool_p_mm, *m.tool_v_mmps, *m.tool_w_radps, m.state))
        elif key == "TWIST":
            data[key].add(t, (*m.v_mmps, *m.w_radps, m.mode))
        elif key == "STATUS":
            data[key].add(t, (m.error_norm, m.error_px, m.state, m.step, m.nsteps,
                              m.step_name, m.request_id))
        else:
            pts = dict(zip(m.point_names, (tuple(p) for p in m.points_mm)))
            data[key].add(t, (*m.tool_p_mm, closest_corners(pts)))
            data["TARGET_POINTS"] = {n: p for n, p in pts.items() if n.startswith("target.")}
    log.close()
    notes = []
    for key in CHANNELS:
        if not data[key]:
            notes.append(f"no {prefix}HANDEYE_{key} messages in this log")
        if bad.get(key):
            notes.append(f"{bad[key]} {prefix}HANDEYE_{key} messages did not decode (skipped)")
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
            color="0.35", wrap=True)


def _save(plt, fig, title, path, grid=()):
    """Grids the axes in grid, titles the figure and writes it to path (PNG, 100 dpi)."""
    for ax in grid:
        ax.grid(True, alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_path(plt, data, out, title):
    fig, axes = plt.subplots(1, 2, figsize=(11, 5))
    arm, truth, tgt = data["ARM_STATE"], data["SIM_TRUTH"], data["TARGET_POINTS"]
    for ax, (i, j, xl, yl) in zip(axes, ((0, 1, "x (mm)", "y (mm)"), (1, 2, "y (mm)", "z (mm)"))):
        drawn = False
        if arm:
            ax.plot(arm.col(i), arm.col(j), "-", lw=1, label="tool, ARM_STATE")
            ax.plot(arm.col(i)[-1:], arm.col(j)[-1:], "o", ms=4, color="C0")
            drawn = True
        if truth:
            ax.plot(truth.col(i), truth.col(j), "--", lw=1, label="tool, SIM_TRUTH")
            drawn = True
        if tgt:
            ax.plot([p[i] for p in tgt.values()], [p[j] for p in tgt.values()], "s", ms=4,
                    color="C3", label="target corners (true)")
            drawn = True
        if not drawn:
            _note(ax, "no ARM_STATE or SIM_TRUTH in this log:\nno tool path")
        else:
            ax.legend(fontsize=8)
            ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.grid(True, alpha=0.3)
    axes[0].set_title("x/y projection")
    axes[1].set_title("y/z projection")
    _save(plt, fig, title, os.path.join(out, "path.png"))


def plot_motion(plt, data, out, title):
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    arm, tw, truth = data["ARM_STATE"], data["TWIST"], data["SIM_TRUTH"]
    if tw or arm:
        if tw:
            a1.plot(tw.t, [math.hypot(*r[0:3]) for r in tw.rows], "-", lw=1,
                    label="|u| commanded (TWIST), mm/s")
        if arm:
            a1.plot(arm.t, [math.hypot(*r[3:6]) for r in arm.rows], "-", lw=1,
                    label="|v| measured (ARM_STATE), mm/s")
        a1b = a1.twinx()
        if tw:
            a1b.plot(tw.t, [math.degrees(math.hypot(*r[3:6])) for r in tw.rows], ":", lw=1,
                     color="C3", label="|w| commanded, deg/s")
        if arm:
            a1b.plot(arm.t, [math.degrees(math.hypot(*r[6:9])) for r in arm.rows], ":", lw=1,
                     color="C4", label="|w| measured, deg/s")
        a1b.set_ylabel("deg/s")
        a1.legend(fontsize=8, loc="upper left")
        a1b.legend(fontsize=8, loc="upper right")
    else:
        _note(a1, "no TWIST or ARM_STATE in this log: no velocities")
    a1.set(ylabel="mm/s", title="velocity magnitudes")
    if arm or truth:
        for k, name in enumerate("xyz"):
            if arm:
                a2.plot(arm.t, arm.col(k), "-", lw=1, color=f"C{k}", label=f"{name} ARM_STATE")
            if truth:
                a2.plot(truth.t, truth.col(k), "--", lw=1, color=f"C{k}",
                        label=f"{name} SIM_TRUTH")
        a2.legend(fontsize=8, ncol=3)
    else:
        _note(a2, "no ARM_STATE or SIM_TRUTH in this log: no positions")
    a2.set(ylabel="mm (world)", xlabel="time (s)", title="Cartesian positions of the tool")
    _save(plt, fig, title, os.path.join(out, "motion.png"), grid=(a1, a2))


def plot_error(plt, data, out, title):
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
    _save(plt, fig, title, os.path.join(out, "error.png"), grid=(ax,))


def plot_truth(plt, data, out, title):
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
    _save(plt, fig, title, os.path.join(out, "truth.png"), grid=(a1, a2))


def summary(data, counts, notes, path):
    def rng(series, idx):
        if not series:
            return None
        return [[min(series.col(i)), max(series.col(i))] for i in idx]
    st = data["STATUS"]
    return {
        "log": os.path.abspath(path), "counts": counts, "notes": notes,
        "time_span_s": max([s.t[-1] for s in (data[k] for k in CHANNELS) if s] or [0.0]),
        "arm_tool_range_mm": rng(data["ARM_STATE"], (0, 1, 2)),
        "truth_tool_range_mm": rng(data["SIM_TRUTH"], (0, 1, 2)),
        "twist_speed_max_mmps": max((math.hypot(*r[0:3]) for r in data["TWIST"].rows),
                                    default=None),
        "error_norm_last": st.rows[-1][0] if st else None,
        "closest_corners_min_mm": min((r[3] for r in data["SIM_TRUTH"].rows
                                       if r[3] is not None), default=None),
        "figures": ["path.png", "motion.png", "error.png", "truth.png"],
    }


def plot(path, out=None, prefix="", title=None):
    """Draws the four figures of log path into out (default <log>.plots/). Returns the
    summary dict (also written as plots.json)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out = out or (os.path.splitext(path)[0] + ".plots")
    os.makedirs(out, exist_ok=True)
    data, counts, notes = read_log(path, prefix)
    title = title or os.path.basename(path)
    plot_path(plt, data, out, title)
    plot_motion(plt, data, out, title)
    plot_error(plt, data, out, title)
    plot_truth(plt, data, out, title)
    s = summary(data, counts, notes, path)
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
    a = ap.parse_args(argv)
    if not os.path.isfile(a.log):
        sys.exit(f"handeye plot: {a.log}: no such file")
    s = plot(a.log, a.out, a.prefix, a.title)
    for n in s["notes"]:
        print(f"note: {n}")
    total = sum(s["counts"].values())
    print(f"handeye plot: {total} messages over {s['time_span_s']:.1f} s -> "
          + ", ".join(os.path.join(s["out"], f) for f in s["figures"]))
    return 0
