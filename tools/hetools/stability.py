"""tools/handeye stability-map: Figure 5 of the report (4.1) from build/bin/stability-map.

Writes, for a camera rotation error +dth (cameras pointed together) and -dth (apart), the CSV
maps of the 2-D positioning problem and the 6-DOF pose problem, a 2x2 PNG plot with the analytic
curves of eq. 27-30 (eq. 29 corrected) drawn over the 2-D maps, and runs the numeric check that
the 2-D boundary lies on those curves within the grid step (non-zero exit if it does not).

--delay D prints instead the margin of the discrete loop with a delay of D control periods
(capture -> the twist taking effect) without and with the daemon's delay compensation: the
spectral radius against the gain k1 T and the largest stable k1 T both ways, for the pose skill
under the rotation error --dth and for an exact calibration (non-zero exit if compensation does
not raise the margin).
"""
import argparse
import csv
import math
import os
import subprocess
import sys

from hetools import paths


def read_map(path):
    rows = {"2d": [], "6dof": []}
    with open(path) as f:
        for r in csv.DictReader(f):
            rows[r["problem"]].append((float(r["x"]), float(r["z"]), int(r["stable"])))
    return rows


def curves(dth):
    """The analytic det M = 0 curves (eq. 27-30) for dth1 = dth, dth2 = -dth, as polylines."""
    d1, d2 = dth, -dth
    xs = [i / 50.0 - 3 for i in range(301)]
    out = [("eq. 27", xs, [0.0] * len(xs))]
    out.append(("eq. 28", xs, [math.tan(d1) * (x - 1) for x in xs]))
    out.append(("eq. 29 (corr.)", xs, [math.tan(d2) * (x + 1) for x in xs]))
    dd = d1 - d2
    cz, r = 1 / math.tan(dd), abs(1 / math.sin(dd))
    ts = [i * 2 * math.pi / 400 for i in range(401)]
    out.append(("eq. 30", [r * math.cos(t) for t in ts], [cz + r * math.sin(t) for t in ts]))
    return out


def main(argv):
    ap = argparse.ArgumentParser(prog="tools/handeye stability-map", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dth", type=float, default=0.3, help="rotation error, rad (default 0.3)")
    ap.add_argument("--step", type=float, default=0.05, help="grid step, half-baselines")
    ap.add_argument("--delay", type=float, default=None,
                    help="only the delayed loop's margin: capture -> effect, control periods (0..32)")
    ap.add_argument("--out-dir", default=os.path.join(paths.BUILD, "stability-map"),
                    help="where the CSV files and stability-map.png go")
    a = ap.parse_args(argv)
    if not (0 < abs(a.dth) < 1.2) or not (0.005 <= a.step <= 0.5):
        print("handeye stability-map: need 0 < |dth| < 1.2 and 0.005 <= step <= 0.5", file=sys.stderr)
        return 2
    exe = os.path.join(paths.BIN, "stability-map")
    if not os.path.exists(exe):
        print(f"handeye stability-map: {exe} is missing: run 'make' first", file=sys.stderr)
        return 2
    if a.delay is not None:
        if not 0 <= a.delay <= 32:
            print("handeye stability-map: need 0 <= delay <= 32", file=sys.stderr)
            return 2
        return subprocess.call([exe, "--dth", repr(a.dth), "--delay", repr(a.delay)])
    os.makedirs(a.out_dir, exist_ok=True)
    maps = {}
    rc = 0
    for d in (abs(a.dth), -abs(a.dth)):
        path = os.path.join(a.out_dir, f"stability_{'together' if d > 0 else 'apart'}.csv")
        subprocess.check_call([exe, "--dth", repr(d), "--step", repr(a.step), "--out", path])
        maps[d] = read_map(path)
        rc |= subprocess.call([exe, "--dth", repr(d), "--step", repr(a.step), "--check"])
        print(f"wrote {path}")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axs = plt.subplots(2, 2, figsize=(10, 10))
    for col, d in enumerate((abs(a.dth), -abs(a.dth))):
        for row, prob in enumerate(("2d", "6dof")):
            ax = axs[row][col]
            pts = maps[d][prob]
            for val, colr, lab in ((1, "tab:green", "stable"), (0, "tab:red", "unstable"),
                                   (-1, "0.85", "undefined")):
                sel = [(x, z) for x, z, s in pts if s == val]
                if sel:
                    ax.scatter([p[0] for p in sel], [p[1] for p in sel], s=4, c=colr, marker="s",
                               label=lab, linewidths=0)
            if prob == "2d":
                styles = ("k-", "b--", "m--", "k:")
                for (name, xs, zs), st in zip(curves(d), styles):
                    ax.plot(xs, zs, st, lw=1.5, label=name, zorder=3)
            ax.plot([-1, 1], [0, 0], "k^", ms=8)
            ax.set_xlim(-3, 3)
            ax.set_ylim(0, 6)
            ax.set_aspect("equal")
            ax.set_xlabel("x (half-baselines)")
            ax.set_ylabel("z")
            what = "pointed together" if d > 0 else "pointed apart"
            ax.set_title(f"{'2-D positioning' if prob == '2d' else '6-DOF pose'}: {what} {abs(d):g} rad")
            if row == 0:
                ax.legend(fontsize=7, loc="upper right", framealpha=0.9)
    fig.tight_layout()
    png = os.path.join(a.out_dir, "stability-map.png")
    fig.savefig(png, dpi=110)
    print(f"wrote {png}")
    return rc
