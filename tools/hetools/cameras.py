"""tools/handeye cameras: cameras files (config/cameras.ini's format) for the tools.

  tools/handeye cameras perturb --shift-mm 50 --rot-deg 5 --focal 1.1 --out FILE [--in FILE]
      a copy of a cameras file whose [nominal.cameraN] calibration is wrong by that much
      (each camera moved by shift-mm, turned by rot-deg about an axis across its optical axis,
      focal lengths scaled by focal): a bad calibration to start from ([true.*] are kept);
  tools/handeye cameras use FILE
      sends FILE's [nominal.camera0/1] to the running daemon (skill_request_t
      CMD_SET_CAMERAS): the calibration it uses from its next cycle on.
"""
import argparse
import math
import sys

from hetools import channels, command, geom, ini, lcmutil, req, rundir

KEYS = ("width", "height", "fx_px", "fy_px", "cx_px", "cy_px", "k1", "k2", "p1", "p2")


def vec(sec, key):
    return [float(x) for x in str(sec.items[key]).replace(",", " ").split()]


def nominal(path, text=None):
    """[(c, R, intrinsics dict)] of the [nominal.camera0/1] sections of path (or of text, a
    cameras file's contents, that path names in errors). Raises ini.IniError, KeyError,
    ValueError."""
    secs = ini.load(path) if text is None else ini.parse(text, path)
    out = []
    for i in (0, 1):
        s = secs[f"nominal.camera{i}"]
        c = vec(s, "c_mm")
        R = geom.look_at(c, vec(s, "look_at_mm"), vec(s, "up"))
        out.append((c, R, {k: float(s.items[k]) for k in KEYS}))
    return out


def section_text(name, c, R, intr, extra=""):
    """One [name] section holding the camera (c, R) exactly: look_at = c + 1000 z, up = -y."""
    look = [c[k] + 1000.0 * R[2][k] for k in range(3)]
    up = [-R[1][k] for k in range(3)]
    lines = [f"[{name}]"]
    for k in KEYS:
        v = intr[k]
        lines.append(f"{k} = {int(v) if k in ('width', 'height') else repr(float(v))}")
    lines.append("c_mm = " + ", ".join(repr(float(x)) for x in c))
    lines.append("look_at_mm = " + ", ".join(repr(float(x)) for x in look))
    lines.append("up = " + ", ".join(repr(float(x)) for x in up))
    return "\n".join(lines) + "\n" + extra + "\n"


def perturb(src, dst, shift_mm, rot_deg, focal):
    """Writes dst: src with its nominal cameras moved, turned and their focal lengths scaled
    (the [true.*] sections copied as they are)."""
    import numpy as np
    text = open(src).read()
    out = [f"# {src} with the nominal calibration {shift_mm:g} mm and {rot_deg:g} deg off and its\n"
           f"# focal lengths x {focal:g} (tools/handeye cameras perturb)\n\n"]
    for i, (c, R, intr) in enumerate(nominal(src)):
        R = np.asarray(R)
        # across the optical axis: camera 0 along its image x and y, camera 1 the other way
        sgn = 1.0 if i == 0 else -1.0
        d = sgn * (R[0] + R[1]) / math.sqrt(2.0)
        c2 = np.asarray(c) + shift_mm * d
        axis = sgn * (R[0] - 0.5 * R[1])
        R2 = geom.camera_turn(R, np.radians(rot_deg) * axis / np.linalg.norm(axis))
        intr = dict(intr, fx_px=intr["fx_px"] * focal, fy_px=intr["fy_px"] * focal)
        out.append(section_text(f"nominal.camera{i}", c2, R2, intr))
    # the true cameras as the source has them
    keep, cur = [], None
    for line in text.splitlines():
        s = line.strip()
        if s.startswith("["):
            cur = s.strip("[]").strip()
        if cur and cur.startswith("true."):
            keep.append(line)
    with open(dst, "w") as f:
        f.write("".join(out) + "\n".join(keep) + "\n")


def set_daemon_cameras(cm, h, path, timeout_s=3.0):
    """CMD_SET_CAMERAS with the text of the cameras file path (raises CommandError)."""
    r = req.request(h, h.skill_request_t.CMD_SET_CAMERAS)
    with open(path) as f:
        r.task_text = f.read()
    return req.deliver(cm, r, f"calibration {path}", timeout_s)


def main(argv):
    ap = argparse.ArgumentParser(prog="tools/handeye cameras", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="what", required=True)
    p = sub.add_parser("perturb", help="a copy with a wrong nominal calibration")
    p.add_argument("--in", dest="src", default=rundir.paths.DEFAULT_CAMERAS)
    p.add_argument("--out", required=True)
    p.add_argument("--shift-mm", type=float, default=50.0)
    p.add_argument("--rot-deg", type=float, default=5.0)
    p.add_argument("--focal", type=float, default=1.0)
    u = sub.add_parser("use", help="send a cameras file's calibration to the running daemon")
    u.add_argument("file")
    req.add_bus_args(u)
    a = ap.parse_args(argv)
    if a.what == "perturb":
        perturb(a.src, a.out, a.shift_mm, a.rot_deg, a.focal)
        print(f"cameras: wrote {a.out}")
        return 0
    lc = lcmutil.connect(rundir.lcm_url(a.lcm_url))
    prefix = a.prefix if a.prefix is not None else rundir.channel_prefix()
    h = lcmutil.types()
    try:
        set_daemon_cameras(command.Commander(lc, prefix, name="handeye-cameras"), h, a.file)
    except command.CommandError as e:
        print(f"cameras: {e}", file=sys.stderr)
        return 1
    print(f"cameras: the daemon uses {a.file}")
    return 0
