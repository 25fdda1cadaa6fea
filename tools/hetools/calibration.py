"""tools/handeye calibration: the calibration the running daemon uses (its CALIBRATION).

  tools/handeye calibration show
      prints it: per camera the centre, the drift from the cameras file (mm, deg), the
      reprojection RMS on the online window, updates and rollbacks;
  tools/handeye calibration save FILE
      writes it as a cameras file (config/cameras.ini's [nominal.camera0/1] format, the same
      pose exactly: look_at = c + 1000 z, up = -y) that the daemon accepts ([daemon] cameras,
      or 'tools/handeye cameras use FILE').

With [online] enabled the daemon refines its cameras while it runs (docs/daemon.md "Online
calibration"); else this is the cameras file it was given. Exit 0 done, 1 no CALIBRATION within
--timeout, 2 bad arguments.
"""
import argparse
import sys

from hetools import cameras, channels, lcmutil, req, rundir


def wait_calibration(lc, prefix, h, timeout_s):
    """The next CALIBRATION within timeout_s, or None."""
    from hetools import init_tracker as it
    return it.wait_one(lc, channels.name(channels.CALIBRATION, prefix), h.calibration_t.decode,
                       timeout_s)


def file_text(m):
    """The cameras file of a CALIBRATION message."""
    out = ["# the calibration the daemon used (tools/handeye calibration save): online "
           + ("on" if m.online else "off") + "\n"]
    for i in (0, 1):
        R = [list(m.R[i][3 * a:3 * a + 3]) for a in range(3)]
        intr = {"width": m.width[i], "height": m.height[i], "fx_px": m.fx_px[i],
                "fy_px": m.fy_px[i], "cx_px": m.cx_px[i], "cy_px": m.cy_px[i],
                "k1": m.dist[i][0], "k2": m.dist[i][1], "p1": m.dist[i][2], "p2": m.dist[i][3]}
        out.append(f"# camera {i}: {m.drift_mm[i]:.2f} mm and {m.drift_deg[i]:.3f} deg from the "
                   f"cameras file, {m.updates[i]} updates, {m.rollbacks[i]} rollbacks\n")
        out.append(cameras.section_text(f"nominal.camera{i}", list(m.c_mm[i]), R, intr))
    return "".join(out)


def show(m):
    print(f"calibration: online {'on' if m.online else 'off'}")
    for i in (0, 1):
        c = ", ".join(f"{x:.2f}" for x in m.c_mm[i])
        rms = f"{m.rms_px[i]:.2f} px" if m.rms_px[i] >= 0 else "n/a"
        print(f"  camera {i}: centre ({c}) mm, drift {m.drift_mm[i]:.2f} mm {m.drift_deg[i]:.3f} "
              f"deg, window {m.window[i]} frames RMS {rms}, {m.updates[i]} updates, "
              f"{m.rollbacks[i]} rollbacks")
    if m.event:
        print(f"  last: {m.event}")


def main(argv):
    ap = argparse.ArgumentParser(prog="tools/handeye calibration", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="what", required=True)
    s = sub.add_parser("save", help="write the daemon's calibration as a cameras file")
    s.add_argument("file")
    sh = sub.add_parser("show", help="print the daemon's calibration")
    for p in (s, sh):
        req.add_bus_args(p)
        p.add_argument("--timeout", type=float, default=3.0, metavar="S",
                       help="wait this long for a CALIBRATION (default %(default)g s)")
    a = ap.parse_args(argv)
    lc = lcmutil.connect(rundir.lcm_url(a.lcm_url))
    prefix = a.prefix if a.prefix is not None else rundir.channel_prefix()
    m = wait_calibration(lc, prefix, lcmutil.types(), a.timeout)
    if m is None:
        print(f"calibration: no CALIBRATION from the daemon within {a.timeout:g} s",
              file=sys.stderr)
        return 1
    if a.what == "show":
        show(m)
        return 0
    with open(a.file, "w") as f:
        f.write(file_text(m))
    print(f"calibration: wrote {a.file} (camera drift {m.drift_mm[0]:.2f} / {m.drift_mm[1]:.2f} mm)")
    return 0
