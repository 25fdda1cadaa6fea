"""tools/handeye stability --cameras FILE: the stability margin of a skill for the true cameras
([true.camera0/1], with their bumps) against the assumed ones ([nominal.camera0/1]) of FILE, at
a goal point: min Re of the eigenvalues of eq. 26's loop matrix (1 = exact calibration, <= 0
outside the stability region), the offline counterpart of the daemon's STATUS margin. JSON on
stdout (build/bin/stability-margin)."""
import argparse
import os
import subprocess
import sys

from hetools import paths


def main(argv):
    ap = argparse.ArgumentParser(prog="tools/handeye stability", description=__doc__)
    ap.add_argument("--cameras", required=True, help="cameras file: [true.*] and [nominal.*]")
    ap.add_argument("--skill", default="position",
                    choices=("position", "pose", "align", "align_point", "gamma"))
    ap.add_argument("--point", type=float, nargs=3, metavar=("X", "Y", "Z"),
                    default=(350.0, 0.0, 170.0), help="goal point, W, mm")
    ap.add_argument("--lines", type=float, nargs=12, metavar="V",
                    help="the tool's lines at the goal: L_d, L_v, M_d, M_v (W, mm)")
    ap.add_argument("--targets", type=float, nargs=9, metavar="V",
                    help="the goal's points P, S, T (W, mm)")
    a = ap.parse_args(argv)
    exe = os.path.join(paths.BIN, "stability-margin")
    if not os.path.exists(exe):
        print(f"handeye stability: {exe} is missing: run 'make' first", file=sys.stderr)
        return 2
    args = [exe, "--cameras", a.cameras, "--skill", a.skill, "--point", *(repr(x) for x in a.point)]
    for opt, vals in (("--lines", a.lines), ("--targets", a.targets)):
        if vals:
            args += [opt, *(repr(x) for x in vals)]
    return subprocess.call(args)
